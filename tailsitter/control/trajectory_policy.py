"""The trajectory policy: Sec. IV's generator flying the 6-DOF plant through the quaternion loop.

Each tick :class:`TrajectoryController` reads the state in the path's vertical plane, asks a
generator of :mod:`tailsitter.control.trajectory` for thrust and pitch (the paper's point
mass, or the plant's own strip model in the regimes of :mod:`tailsitter.control.regimes`,
along a reference that crosses the transition corridor's gaps in dashes,
:mod:`tailsitter.control.transition_plan`), turns the pitch into Eq. 47's quaternion with a
cross-track bank (:class:`LateralGains`), and closes the attitude loop of Eqs. 25-27.
:func:`figure7_controller` is the tuned policy of the 6-DOF Fig. 7 flight. Frames and units
are those of :mod:`tailsitter.control.trajectory` (x along the heading, z up, m, s, rad).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from tailsitter import quaternion as quat
from tailsitter.aero.corridor import GapEnds, Limits, gap_ends
from tailsitter.aero.sections import SectionCurves
from tailsitter.aero.segments import SegmentModel
from tailsitter.aero.trim import SteadyFlight, steady_flights
from tailsitter.control.attitude import (
    AttitudeController,
    AttitudeGains,
    ControlPower,
    cancel_moments,
    mix_elevons,
    mix_elevons_pitch_first,
    tail_first_sink_limit,
)
from tailsitter.control.planned import PlanTracker, TrackedCommand
from tailsitter.control.regimes import MODES, RegimeMachine, TransitionManeuvers
from tailsitter.control.trajectory import (
    PointMass,
    TrajectoryGains,
    ab_terms,
    angle_of_attack,
    closing_bounds,
    consistent_command,
    desired_quaternion,
    strip_command,
    trimmed_loads,
)
from tailsitter.control.transition_plan import BranchTable, CorridorReference, plan_crossings
from tailsitter.params import VehicleParams
from tailsitter.paths import LongitudinalPath, PathSample, figure7_path
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.plan import Plan, TrackerWeights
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
INTEGRAL_LIMIT_M_S2 = 2.0  # the nose-up integral's authority per axis (the altitude PID's cap)
MIN_SINE = 0.1  # a dash's height-holding thrust divides by sin(pitch): not below this
# Nose high, the corridor's steady flight is looked up for references faster than this, on
# flight paths shallower than this (vertical climbs and descents are hover).
MIN_TABLED_SPEED_M_S, TABLED_CLIMB_RAD = 1.0, math.radians(60.0)
# A planned tip-over hands over to the wing-borne regime where its plan reaches the wing-borne
# branch's slowest speed, the angle of attack within a degree of the regime's limit.
HANDOVER_SPEED_RATIO = 1.0
HANDOVER_ALPHA_MARGIN_RAD = math.radians(1.0)
# A transition back hands over once its plan hovers (see TrajectoryController._handover).
HOVER_HANDOVER_SPEED_M_S = 0.5
HOVER_HANDOVER_PITCH_RAD = math.radians(5.0)
ROW_ALPHA_GRID_RAD = (math.radians(-20.0), math.radians(120.0), math.radians(3.0))  # the tables' search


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
      plant's own trimmed loads (the corridor's equilibrium with the reference's acceleration),
      along the path with its corridor gaps crossed in dashes (:func:`plan_crossings`, the
      branch ends read off the corridor with ``transitions``' margins), in the regimes of
      :class:`~tailsitter.control.regimes.RegimeMachine` (``hover_gains`` nose up, ``gains``
      wing-borne), and an attitude loop made uniform over the envelope: its gains scaled by the
      design control effectiveness over the present one
      (:func:`tailsitter.aero.segments.control_moments`, within ``gain_scale_limits``: the
      elevons work several times harder at 10 m/s than in hover), the elevator and the
      aileron cancelling the aerodynamic pitching and rolling moments at the measured state
      (the loop then places the poles of a rigid body), and the command's pitch rate fed
      forward. The pitch command moves at most at ``pitch_rate_limit_rad_s`` outside the
      dashes.

    ``plans`` (with ``aero``): the path's transitions planned (:func:`tailsitter.planning.plan_path`)
    instead of dashed, all of the plans' directions (tip-overs, transitions back). Inside a
    plan's window its tracker (:class:`PlanTracker`, with ``tracker``'s takeover and stall
    guard) commands the thrust and the elevator; the
    roll and yaw channels, the cross-track bank and the elevon mixer stay this policy's, with
    the pitch of the desired attitude the measured one (so that the attitude loop's pitch
    channel, whose output the tracker replaces, sees no error).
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
        plans: tuple[Plan, ...] = (),
        tracker: TrackerWeights | None = None,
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
            sink_speed_limit_m_s=(
                nose_up.sink_speed_limit_m_s
                if aero is None
                else min(
                    nose_up.sink_speed_limit_m_s,
                    tail_first_sink_limit(aero, params.weight_n, self.transitions.sink_aileron_fraction),
                )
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
        self._params = params
        self._power = power
        self._along = (math.cos(heading_rad), math.sin(heading_rad))
        self._origin: tuple[float, float, float] | None = None
        ts = self.transitions
        if aero is not None:
            limits = Limits.from_vehicle(params, aero.section)

            def ends(gamma: float) -> GapEnds | None:
                assert aero is not None
                return gap_ends(
                    params,
                    aero,
                    gamma,
                    limits=limits,
                    throw_fraction=ts.throw_fraction,
                    stall_margin_rad=ts.stall_margin_rad,
                )

            throw = ts.throw_fraction * limits.elevator_rad

            def flight(gamma: float, speed: float) -> SteadyFlight | None:
                assert aero is not None
                found = steady_flights(params, aero, speed, gamma, alpha_grid_rad=ROW_ALPHA_GRID_RAD)
                ok = [f for f in found if limits.feasible(f) and abs(f.delta_e_rad) <= throw]
                return max(ok, key=limits.throw_margin_rad, default=None)

            self.branches = BranchTable(ends, flight)
        else:
            self.branches = BranchTable(lambda gamma: None)
        if plans and aero is None:
            raise ValueError("planned transitions need the strip model (aero)")
        self.trackers = tuple(PlanTracker(plan, self._limit, tracker) for plan in plans)
        crossings = (
            plan_crossings(
                path,
                self.branches,
                ts.crossing_pitch_rate_rad_s,
                pull_up_speed_ratio=ts.pull_up_speed_ratio,
                wing_speed_ratio=ts.wing_speed_ratio,
                gravity_m_s2=model.gravity_m_s2,
            )
            if aero
            else ()
        )
        # A direction planned is dashed nowhere (the plans cover its every transition).
        planned = {p.window.forward for p in plans}
        crossings = tuple(c for c in crossings if c.forward not in planned)
        self.reference = CorridorReference(path, crossings)
        windows = tuple((p.start_s, self._handover(p), p.window.forward) for p in plans)
        self.regimes = RegimeMachine(ts, crossings, self.branches.steady, windows)
        # Nose high, the pitch may go as low as the thrust-borne branch reaches (less a margin).
        lowest = min((e.thrust_borne.pitch_rad for e in self.branches.computed), default=math.inf)
        self._nose_up_floor = min(HOVER_PITCH_RAD - ts.tilt_limit_rad, lowest) - ts.branch_pitch_margin_rad
        self.reset()

    def _handover(self, plan: Plan) -> float:
        """When a plan hands the vehicle back to the generator, s: a tip-over as soon as the
        plan flies on the wing (its airspeed at the wing-borne branch's slowest on its flight
        path, its angle of attack within a degree of ``alpha_limit_deg``), where the
        generator's wing-borne regime, with its stall protection and moment cancellation, is
        the surer pilot: flown on, the slow end of the plan's wing-borne flight sits a degree
        or two below the stall, where the 6-DOF plant drops a wing (the pitch plane has no
        roll to drop) and the gains of a linearisation that jumps across the stall's kink do
        not hold it; a transition back as soon as the plan hovers after its segment (slower
        than ``HOVER_HANDOVER_SPEED_M_S``, the nose within ``HOVER_HANDOVER_PITCH_RAD`` of
        vertical), where the nose-up regime holds the hover: flown on to the window's end, the
        plan's last seconds of hover wobble by +-10 deg of pitch with the elevator stepping
        at the knot rate (the planner's terms no longer pull there), and the 6-DOF flight
        followed them."""
        nominal = plan.nominal
        if not plan.window.forward:
            for i in range(nominal.shape[0]):
                t = float(plan.control_times_s[i])
                if t < plan.window.segment_end_s:
                    continue
                speed = math.hypot(float(nominal[i, pp.X_DOT]), float(nominal[i, pp.Z_DOT]))
                upright = abs(float(nominal[i, pp.PITCH]) - 0.5 * math.pi) <= HOVER_HANDOVER_PITCH_RAD
                if speed < HOVER_HANDOVER_SPEED_M_S and upright:
                    return t
            return plan.end_s
        ts = self.transitions
        for i in range(nominal.shape[0]):
            t = float(plan.control_times_s[i])
            if t < plan.window.segment_start_s:
                continue
            vx, vz = float(nominal[i, pp.X_DOT]), float(nominal[i, pp.Z_DOT])
            gamma = math.atan2(vz, vx)
            here = self.branches.at(gamma)
            alpha = float(nominal[i, pp.PITCH]) - gamma
            fast = here is not None and math.hypot(vx, vz) >= here.wing_speed_m_s * HANDOVER_SPEED_RATIO
            if fast and alpha <= ts.alpha_limit_rad + HANDOVER_ALPHA_MARGIN_RAD:
                return t
        return plan.end_s

    @property
    def rate_hz(self) -> float:
        return self._rate_hz

    @property
    def mode(self) -> str:
        return self.regimes.mode

    def reset(self) -> None:
        self.attitude.reset()
        self.regimes.reset()
        for tracker in self.trackers:
            tracker.reset()
        self._origin = None
        self._pitch_guess = HOVER_PITCH_RAD  # where the next root search starts
        self._pitch_out = HOVER_PITCH_RAD  # the (rate-limited) command of the last tick
        self._dash_from = HOVER_PITCH_RAD  # the pitch the present dash started from
        self._entry_speed = 0.0  # the airspeed the present dash started at
        self._bleeding = False  # a pull-up has reached its climb and is bleeding its speed
        self._last_step = 0.0
        self._stall_relief = 0.0  # wing-borne: how far the pitch bound is lowered, rad
        self._thrust = self.model.mass_kg * self.model.gravity_m_s2
        self._integrated_mode = self.regimes.mode  # the regime the attitude integral belongs to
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
        extra: dict[str, float] = {}
        scales: tuple[float, float, float] | None = None
        feedforward: tuple[float, float, float] | None = None
        if self.aero is None:
            reference = on_path
            command = consistent_command(
                self.model, self.gains, (x, z), (x_dot, z_dot), reference, self._pitch_guess
            )
            pitch_root, thrust_cmd, alpha = command.pitch_command_rad, command.thrust_n, command.alpha_rad
            self._pitch_guess = pitch_root
        else:
            reference = self.reference.sample(time_s)
            mode = self.regimes.update(on_path, reference, z, math.hypot(x_dot, z_dot))
            if mode != self._integrated_mode:
                # A dash starts from the pitch commanded last and hands its own on to the generator.
                self._pitch_guess = self._dash_from = self._pitch_out
                self._entry_speed = math.hypot(x_dot, z_dot)
                self._bleeding = False
            if mode == "planned":
                return self._planned(time_s, state, on_path, (x, y, z), (x_dot, y_dot, z_dot), pitch)
            pitch_root, thrust_cmd, scales, feedforward, extra = self._strip_policy(
                time_s, pitch, state, reference, (x, z), (x_dot, z_dot)
            )
            extra.update(self._plan_telemetry(None))
            alpha = angle_of_attack(pitch_root, x_dot, z_dot)
        # Rate-limit the command the attitude loop sees (the dashes are ramps already).
        dash = self.regimes.crossing is not None
        limit = (math.inf if dash else self.pitch_rate_limit_rad_s) / self._rate_hz
        step = min(max(pitch_root - self._pitch_out, -limit), limit)
        self._pitch_out += step
        pitch_cmd = self._pitch_out
        if self.aero is None:
            pitch_rate = 0.0
        elif self.regimes.mode == "tip_over" and self.regimes.crossing is not None:
            pitch_rate = self.regimes.crossing.pitch_at(time_s, self._dash_from)[1]
        else:
            pitch_rate = step * self._rate_hz
        desired, bank = self._banked_attitude(pitch_cmd, y, y_dot)
        # The integral (the servos' sag under the wing-borne hinge loads) works wing-borne and
        # pulling up, from zero at each regime change: it must not carry one regime's trim
        # into the next.
        mode = self.regimes.mode
        if self.aero is not None and mode != self._integrated_mode:
            self.attitude.reset()
            self._integrated_mode = mode
        # Eq. 47's attitude pitches about body y, so the command's pitch rate is q.
        out = self.attitude(
            state,
            desired,
            channel_scales=scales,
            feedforward_rad=feedforward,
            desired_rates_rad_s=(0.0, pitch_rate, 0.0),
            integrate=self.aero is None or mode in ("wing", "pull_up"),
        )
        left, right = mix_elevons(out.delta_a_rad, out.delta_e_rad, self._limit)
        rudder = out.delta_r_rad
        if self.aero is not None and mode == "landed":
            # Standing, motor off, the surfaces have no slipstream to work in; held neutral,
            # their servos do not rock the airframe on its feet (their reaction would).
            left = right = rudder = 0.0
        throttle = min(math.sqrt(max(thrust_cmd, 0.0) / self._max_thrust), 1.0)
        # Commands and errors are the path's (what Fig. 7 plots); the reference the generator
        # tracks (the path, with its dashes across the corridor's gaps) is x_ref_m, z_ref_m.
        xp, zp = on_path.position_m
        xd, zd = reference.position_m
        self._telemetry = {
            **_path_telemetry((x, y, z), (xp, zp), (xd, zd), pitch, (pitch_cmd, pitch_root)),
            "thrust_cmd_n": thrust_cmd,
            "alpha_model_rad": alpha,
            "bank_cmd_rad": bank,
            **out.telemetry(),
            "throttle_cmd": throttle,
            **extra,
        }
        return Command(throttle, left, right, rudder)

    def _strip_policy(
        self,
        time_s: float,
        pitch: float,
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
        mode = self.regimes.mode
        m, g = self.model.mass_kg, self.model.gravity_m_s2
        x_dot, z_dot = velocity
        speed = math.hypot(x_dot, z_dot)
        gamma = math.atan2(z_dot, x_dot)
        known = self._nose_up_integral(position, velocity, reference)
        relief = self._update_stall_relief(pitch - gamma)
        # The attitude loop's inputs: the moments to cancel and the control power at the state.
        cancel = cancel_moments(self._params, aero, state, self._power, scale_limits=self.gain_scale_limits)
        consistent = True
        trim = moment = 0.0
        crossing = self.regimes.crossing
        if mode == "landed":
            pitch_root, thrust = HOVER_PITCH_RAD, 0.0
            self._pitch_guess = pitch_root
        elif crossing is not None and crossing.forward:
            # The tip-over: the pitch ramps to the wing-borne end's, the thrust holds the height
            # at the pitch the vehicle has (in the gap it does not hold the one commanded).
            pitch_root = crossing.pitch_at(time_s, self._dash_from)[0]
            _, b_term = ab_terms(g, 0.0, 0.0, self.gains, position, velocity, reference)
            fx, fz, trim, moment = trimmed_loads(aero, pitch, x_dot, z_dot, self._thrust, self._limit)
            up = fx * math.sin(pitch) - fz * math.cos(pitch)
            thrust = (-m * b_term - known[1] - up) / max(math.sin(pitch), MIN_SINE)
            self._pitch_guess = pitch_root
        elif crossing is not None:
            # The pull-up: the angle of attack at its limit lifts the flight path toward the climb
            # with no gap (the pitch rising at most at the crossing rate), the thrust holding the
            # entry speed; near that climb, the bleed: the pitch that climb's steady flights have
            # at the speed of the moment (the corridor's, trimmable all the way down), the thrust
            # bleeding the speed to the thrust-borne branch's.
            rate = ts.crossing_pitch_rate_rad_s / self._rate_hz
            self._bleeding = self._bleeding or gamma >= crossing.climb_rad - ts.climb_margin_rad
            steady = self.branches.steady(crossing.climb_rad, speed) if self._bleeding else None
            # Bleeding, that steady flight's angle of attack on the flight path there is, and never
            # less than its pitch (as the speed goes, the path arcs over; the nose must not).
            if steady is None:
                target = gamma + ts.alpha_limit_rad - relief
            else:
                target = max(gamma + steady[0], steady[1])
            target = min(target, HOVER_PITCH_RAD)
            pitch_root = min(max(target, self._pitch_out - rate), self._pitch_out + rate)
            fx, fz, trim, moment = trimmed_loads(aero, pitch_root, x_dot, z_dot, self._thrust, self._limit)
            hold = crossing.exit_speed_m_s if self._bleeding else self._entry_speed
            # The thrust holds the speed along the nose: T + Fx - m g sin(theta) = m a.
            thrust = m * self.gains.kd_per_s * (hold - speed) + m * g * math.sin(pitch_root) - fx
            self._pitch_guess = pitch_root
        else:
            wing = mode == "wing"
            if wing:
                low = max(gamma - ts.alpha_limit_rad, ts.wing_pitch_floor_rad)
                bounds = (low, max(gamma + ts.alpha_limit_rad - relief, low))
                here = self.branches.at(gamma)
                slowest = here.wing_speed_m_s * ts.wing_speed_ratio if here is not None else 0.0
                floor = self.gains.kd_per_s * (slowest - speed)  # a first-order speed floor
            else:
                # Nose high: down to the thrust-borne branch's lowest pitch, or lower where the
                # reference flies a steady flight that needs it (a gap-free climb's slow end).
                low = self._nose_up_floor
                ref_speed = math.hypot(*reference.velocity_m_s)
                ref_gamma = math.atan2(reference.velocity_m_s[1], reference.velocity_m_s[0])
                if ref_speed > MIN_TABLED_SPEED_M_S and abs(ref_gamma) < TABLED_CLIMB_RAD:
                    steady = self.branches.steady(ref_gamma, ref_speed)
                    if steady is not None:
                        low = min(low, steady[1] - ts.branch_pitch_margin_rad)
                bounds = (low, HOVER_PITCH_RAD + ts.tilt_limit_rad)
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
        scales, feedforward, b = cancel.scales, cancel.feedforward_rad, cancel.effectiveness
        extra = {
            "mode": float(MODES.index(mode)),
            "integral_accel_x_m_s2": known[0] / m,
            "integral_accel_z_m_s2": known[1] / m,
            "elevator_trim_rad": trim,
            "pitching_moment_n_m": moment,
            "consistent": float(consistent),
            "stall_relief_rad": self._stall_relief,
            "elevator_feedforward_rad": feedforward[1],
            "effectiveness_a": b[0],
            "effectiveness_e": b[1],
            "effectiveness_r": b[2],
        }
        return pitch_root, thrust_cmd, scales, feedforward, extra

    def _planned(
        self,
        time_s: float,
        state: VehicleState,
        on_path: PathSample,
        position: tuple[float, float, float],
        velocity: tuple[float, float, float],
        pitch: float,
    ) -> Command:
        """A tick inside a plan's window: its tracker's thrust and elevator, this policy's roll,
        yaw and cross-track (see the class notes)."""
        assert self.aero is not None  # plans need the strip model
        tracker = next(t for t in self.trackers if t.plan.covers(time_s))
        x, y, z = position
        x_dot, y_dot, z_dot = velocity
        q = float(state.body_rates_rad_s[1])
        elevator_now = 0.5 * (state.elevon_left_rad + state.elevon_right_rad)
        plane = (x, z, x_dot, z_dot, pitch, q, state.thrust_n / self._max_thrust, elevator_now)
        tracked = tracker.command(time_s, plane)
        desired, bank = self._banked_attitude(pitch, y, y_dot)
        cancel = cancel_moments(
            self._params, self.aero, state, self._power, scale_limits=self.gain_scale_limits
        )
        if self.regimes.mode != self._integrated_mode:
            self.attitude.reset()
            self._integrated_mode = self.regimes.mode
        out = self.attitude(
            state,
            desired,
            channel_scales=cancel.scales,
            feedforward_rad=cancel.feedforward_rad,
            desired_rates_rad_s=(0.0, q, 0.0),
            integrate=False,
        )
        left, right = mix_elevons_pitch_first(out.delta_a_rad, tracked.elevator_rad, self._limit)
        throttle = min(math.sqrt(tracked.thrust_fraction), 1.0)
        thrust_cmd = tracked.thrust_fraction * self._max_thrust
        # The generator takes over from here at the window's end.
        self._pitch_guess = self._pitch_out = self._dash_from = pitch
        self._thrust = thrust_cmd
        self._last_step = 0.0
        nominal = tracked.nominal
        xp, zp = on_path.position_m
        b = cancel.effectiveness
        planned_pitch = float(nominal[pp.PITCH])
        self._telemetry = {
            **_path_telemetry(
                (x, y, z),
                (xp, zp),
                (float(nominal[pp.X]), float(nominal[pp.Z])),
                pitch,
                (planned_pitch, planned_pitch),
            ),
            "thrust_cmd_n": thrust_cmd,
            "alpha_model_rad": angle_of_attack(planned_pitch, x_dot, z_dot),
            "bank_cmd_rad": bank,
            **out.telemetry(),
            "delta_e_cmd_rad": tracked.elevator_rad,
            "throttle_cmd": throttle,
            "mode": float(MODES.index("planned")),
            "integral_accel_x_m_s2": 0.0,
            "integral_accel_z_m_s2": 0.0,
            "elevator_trim_rad": float(nominal[pp.ELEVATOR_CMD]),
            "pitching_moment_n_m": math.nan,
            "consistent": 1.0,
            "stall_relief_rad": 0.0,
            "elevator_feedforward_rad": float(nominal[pp.ELEVATOR_CMD]),
            "effectiveness_a": b[0],
            "effectiveness_e": b[1],
            "effectiveness_r": b[2],
            **self._plan_telemetry(tracked),
        }
        return Command(throttle, left, right, out.delta_r_rad)

    def _banked_attitude(
        self, pitch_rad: float, cross_m: float, cross_rate_m_s: float
    ) -> tuple[quat.Quat, float]:
        """Eq. 47's attitude at ``pitch_rad`` (the path's heading), banked by the cross-track
        hold (:class:`LateralGains`: the cross-track y, m, right of the path positive, and its
        rate) about the path's inertial, horizontal x axis; and that bank, rad."""
        lat = self.lateral
        bank = -(lat.k_rad_per_m * cross_m + lat.kv_rad_per_m_s * cross_rate_m_s)
        bank = min(max(bank, -lat.limit_rad), lat.limit_rad)
        c, s = self._along
        desired = quat.compose(
            desired_quaternion(pitch_rad, self.heading_rad), quat.from_axis_angle((c, s, 0.0), bank)
        )
        return desired, bank

    def _plan_telemetry(self, tracked: TrackedCommand | None) -> dict[str, float]:
        """The planned transitions' columns (none without plans; NaN outside their windows)."""
        if not self.trackers:
            return {}
        if tracked is None:
            nan = math.nan
            return {"plan_active": 0.0, "plan_thrust_cmd": nan, "plan_elevator_cmd_rad": nan}
        return {
            "plan_active": 1.0,
            "plan_thrust_cmd": float(tracked.nominal[pp.THRUST_CMD]),
            "plan_elevator_cmd_rad": float(tracked.nominal[pp.ELEVATOR_CMD]),
        }

    def _update_stall_relief(self, alpha_rad: float) -> float:
        """The stall protection's lowering of the wing-borne pitch bound, rad (regimes.py):
        the integral of the measured angle of attack past ``alpha_limit_deg``, at
        ``stall_relief_per_s``, between 0 and that limit; wing-borne and pulling up only."""
        ts = self.transitions
        if self.regimes.mode not in ("wing", "pull_up"):
            self._stall_relief = 0.0
        else:
            excess = alpha_rad - ts.alpha_limit_rad
            relief = self._stall_relief + ts.stall_relief_per_s * excess / self._rate_hz
            self._stall_relief = min(max(relief, 0.0), ts.alpha_limit_rad)
        return self._stall_relief

    def _nose_up_integral(
        self, position: tuple[float, float], velocity: tuple[float, float], reference: PathSample
    ) -> tuple[float, float]:
        """The nose-up position loop's integral action as a force, N (``hover_gains.ki_per_s3``).

        Integrates the error to the reference at the control period, nose up only (reset in
        every other regime, like the attitude integral: one regime's bias is not another's),
        each axis's acceleration capped at :data:`INTEGRAL_LIMIT_M_S2`. Anti-windup as the
        altitude PID's: nothing is integrated while the last command could not do what was
        asked (thrust clamped at 0 or T_max, or no consistent pitch within the bounds). On an
        axis whose position term is clipped (:func:`closing_bounds`) the error is being closed
        as fast as allowed, so the position error itself is not integrated but the closing
        speed's error is, as the position error a loop in its linear range would have for it,
        ``(e' + clip) kd / kp``:
        zero when the error closes at the allowed speed, and what takes up a thrust-to-weight
        error that would otherwise hold the vehicle short of that speed for the whole closure
        (a plant 10% lighter, at the 0.77 m/s sink limit, would sink at 0.17 m/s: slower than
        a 0.4 m/s descent). The force ``m ki E`` goes to :func:`strip_command` as known, so
        that thrust and pitch make it up.
        """
        gains = self.hover_gains
        ki = gains.ki_per_s3
        if self.regimes.mode != "vertical" or ki == 0.0:
            self._error_integral = (0.0, 0.0)
            return (0.0, 0.0)
        ix, iz = self._error_integral
        if self._achieved:
            cap = INTEGRAL_LIMIT_M_S2 / ki
            dt = 1.0 / self._rate_hz
            k = gains.kp_per_s2 / gains.kd_per_s
            (x, z), (xd, zd) = position, reference.position_m
            (x_dot, z_dot), (xd_dot, zd_dot) = velocity, reference.velocity_m_s
            closing = gains.closing_speed_limit_m_s
            bounds = ((-closing, closing), closing_bounds(gains, zd_dot))
            errors = ((x - xd, x_dot - xd_dot), (z - zd, z_dot - zd_dot))
            integrals = []
            for e_int, (e, e_dot), (low, high) in zip((ix, iz), errors, bounds, strict=True):
                clip = min(max(k * e, low), high)
                linear = e if clip == k * e else (e_dot + clip) / k
                integrals.append(min(max(e_int + linear * dt, -cap), cap))
            ix, iz = integrals
        self._error_integral = (ix, iz)
        m = self.model.mass_kg
        return (m * ki * ix, m * ki * iz)


def figure7_controller(
    params: VehicleParams,
    section: SectionCurves,
    *,
    path: LongitudinalPath | None = None,
    heading_rad: float = 0.0,
    rate_hz: float = 100.0,
    plans: tuple[Plan, ...] = (),
) -> TrajectoryController:
    """The 6-DOF Fig. 7 flight's policy: the strip-model generator, its gains and regimes
    (with ``plans``, the transitions planned instead of dashed).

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
        plans=plans,
    )


def _path_telemetry(
    position: tuple[float, float, float],
    on_path: tuple[float, float],
    reference: tuple[float, float],
    pitch: float,
    pitch_cmd: tuple[float, float],
) -> dict[str, float]:
    """The columns every longitudinal tick logs: the position (x, cross-track y, z; m) against
    the path's (what Fig. 7 plots) and the reference tracked (the path with its dashes, or the
    plan's), the pitch and its command (the generator's and its root), rad."""
    x, y, z = position
    xp, zp = on_path
    return {
        "x_m": x,
        "x_cmd_m": xp,
        "z_m": z,
        "z_cmd_m": zp,
        "x_error_m": x - xp,
        "z_error_m": z - zp,
        "x_ref_m": reference[0],
        "z_ref_m": reference[1],
        "cross_track_m": y,
        "pitch_rad": pitch,
        "pitch_cmd_rad": pitch_cmd[0],
        "pitch_root_rad": pitch_cmd[1],
    }
