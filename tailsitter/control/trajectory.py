"""The feedback-linearising trajectory generator of Sec. IV-B, Eqs. 38-47. Pure functions.

Frame: the paper's longitudinal plane, x forward (north, or along ``heading_rad``), z UP,
gravity (0, -m g). Pitch theta is measured from the horizontal, positive nose up: theta = 0
is level flight, theta = pi/2 is hover (nose up). Errors are actual - desired (the paper's
``x~ = x - xd``). Units: m, s, kg, N, rad.

Decisions (see /work/shared/paper/NOTES.md):

- Eq. 46 is printed ``theta_c = tan^-1(B / A)``. Eq. 41 says ``T/m (cos theta_c, sin theta_c)
  = (-A, -B)``, so the angle is ``atan2(-B, -A)``; the printed form is off by pi whenever
  A > 0 and, in hover (A = 0, B = -g), gives -pi/2 instead of pi/2.
- CL and CD are evaluated at ``alpha = theta - atan2(z', x')`` with the MEASURED pitch, as the
  paper says ("alpha depends on the current theta"). With this, the generator cancels the
  aerodynamic force exactly in the paper's own model whatever the pitch lag; the price is an
  algebraic pitch loop: ``d theta_c / d theta ~ -CL_alpha q S / T``, which in cruise, where
  the thrust only balances the drag, is ``~ -CL_alpha / CD`` (-750 on the NACA 0012 at 2 deg):
  theta_c moves 750 times any pitch deviation. In continuous time this is a strongly
  stabilising (and stiff) loop; evaluated at a control rate with a zero-order hold it needs
  ``(1 - exp(-a h)) |d theta_c / d theta| < 2`` (a: the pitch bandwidth, h: the control
  period), i.e. h < 0.27 ms at a = 10/s. Where CL falls with alpha (the stall) the loop
  gain changes sign and the pitch jumps across: the sudden thrust changes of Fig. 8.
- When the commanded deceleration exceeds what the drag gives, (-A, -B) points backwards and
  theta_c is near +-pi: thrust reversal. A tailsitter cannot do that while the wing flies;
  the path must not ask it (see :data:`tailsitter.paths.FIGURE7_SEGMENTS`).
- At zero airspeed (hover) the flight-path angle ``atan2(0, 0)`` is taken as 0, so alpha =
  theta; the aerodynamic force is proportional to ``V (x', z')`` (Eq. 38) and vanishes there
  whatever alpha, continuously (it is O(V^2)).
- Eq. 47's pitch quaternion ``(0, sin(theta_c/2), 0, cos(theta_c/2))`` is relative to the
  level attitude: theta_c = 0 is the identity attitude relative to NED, i.e. nose north, right
  wing east, belly down. With a heading psi (the azimuth of the nose in level flight, and of
  the belly in hover, clockwise from north) the desired attitude is the heading turn about the
  NED down axis followed by the pitch about the new body y axis:
  ``compose(pitch(theta_c), heading(psi))``. At theta_c = pi/2 this is exactly
  :func:`tailsitter.quaternion.vertical` (psi): nose up, belly toward psi.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

from tailsitter import quaternion as quat
from tailsitter.aero.sections import SectionCurves
from tailsitter.aero.segments import SegmentModel, segment_wrench
from tailsitter.params import VehicleParams
from tailsitter.paths import PathSample
from tailsitter.roots import illinois_step


@dataclasses.dataclass(frozen=True)
class PointMass:
    """The paper's longitudinal vehicle (Sec. IV): mass, wing area, air, gravity, CL and CD."""

    mass_kg: float
    wing_area_m2: float
    air_density_kg_m3: float
    gravity_m_s2: float
    section: SectionCurves

    def __post_init__(self) -> None:
        for key in ("mass_kg", "wing_area_m2", "air_density_kg_m3", "gravity_m_s2"):
            value = getattr(self, key)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"PointMass.{key} must be positive, got {value!r}")

    @classmethod
    def from_vehicle(cls, params: VehicleParams, section: SectionCurves) -> PointMass:
        """Mass, wing area (the paper's Sw), rho and g of a vehicle parameter set."""
        return cls(
            mass_kg=params.mass.mass_kg,
            wing_area_m2=params.wing.area_m2,
            air_density_kg_m3=params.environment.air_density_kg_m3,
            gravity_m_s2=params.environment.gravity_m_s2,
            section=section,
        )

    @property
    def aero_factor_per_m(self) -> float:
        """``rho Sw / (2 m)``, 1/m: Eq. 39's coefficient of ``V (x', z') (CL, CD)``."""
        return self.air_density_kg_m3 * self.wing_area_m2 / (2.0 * self.mass_kg)


@dataclasses.dataclass(frozen=True)
class TrajectoryGains:
    """The error dynamics ``e'' + kd e' + kp e = 0`` of Eq. 42 (natural frequency sqrt(kp)).

    ``feedback_limit_m_s2`` (an addition, infinite by default: the paper's law) clips each
    axis's feedback acceleration ``kd e' + kp e``: a vehicle that cannot brake harder than its
    drag (a wing at L/D ~ 30 brakes at g/30) must not be asked to, or Eq. 46 turns the thrust
    backwards. ``closing_speed_limit_m_s`` (also an addition, infinite by default) writes the
    feedback as ``kd (e' + (kp / kd) e)`` and clips the second term, the speed at which a
    position error is closed: a large error is then made up at that speed, not by a large
    acceleration (a saturated PD, the same law for small errors). ``sink_speed_limit_m_s``
    (an addition, infinite by default) narrows that clip on z where it would close an error
    sinking faster than the limit (``z' >= -limit`` unless the path itself sinks faster): a
    tailsitter descending tail first loses its aileron (the outer elevons meet the air from
    the trailing edge), so the 6-DOF policy closes a height error no faster than it keeps it.

    ``ki_per_s3`` (an addition, zero by default) is integral action: with ``E`` the integral
    of the error, ``E''' + kd E'' + kp E' + ki E = 0``, stable for ``0 <= ki < kp kd``
    (Routh-Hurwitz). The functions here keep no state: the policy that owns the integral
    passes ``m ki E`` to :func:`strip_command` as a known force (the 6-DOF policy does so nose
    up, where a thrust or mass error would otherwise leave a steady height error
    ``delta_a / kp`` and keep a light vehicle off the ground).
    """

    kp_per_s2: float
    kd_per_s: float
    feedback_limit_m_s2: float = math.inf
    closing_speed_limit_m_s: float = math.inf
    ki_per_s3: float = 0.0
    sink_speed_limit_m_s: float = math.inf

    def __post_init__(self) -> None:
        # Eq. 42 is stable for kp > 0, kd > 0 (Routh-Hurwitz for a second-order system).
        if not (self.kp_per_s2 > 0.0 and self.kd_per_s > 0.0):
            raise ValueError(f"kp and kd must be positive, got {self.kp_per_s2}, {self.kd_per_s}")
        if not self.feedback_limit_m_s2 > 0.0:
            raise ValueError(f"the feedback limit must be positive, got {self.feedback_limit_m_s2}")
        if not self.closing_speed_limit_m_s > 0.0:
            raise ValueError(f"the closing speed limit must be positive, got {self.closing_speed_limit_m_s}")
        if not self.sink_speed_limit_m_s > 0.0:
            raise ValueError(f"the sink speed limit must be positive, got {self.sink_speed_limit_m_s}")
        if not 0.0 <= self.ki_per_s3 < self.kp_per_s2 * self.kd_per_s:
            raise ValueError(f"ki must lie in [0, kp kd) for stability, got {self.ki_per_s3}")


@dataclasses.dataclass(frozen=True, slots=True)
class TrajectoryCommand:
    """The generator's output and the quantities it used (for recording).

    ``thrust_n`` (Eq. 45) and ``pitch_command_rad`` (Eq. 46) are the commands; ``a_term`` and
    ``b_term`` are Eqs. 43-44 (m/s^2); alpha (rad), CL and CD are at the measured pitch.
    """

    thrust_n: float
    pitch_command_rad: float
    a_term: float
    b_term: float
    alpha_rad: float
    cl: float
    cd: float


def wrap_angle(angle_rad: float) -> float:
    """An angle in [-pi, pi], rad."""
    if -math.pi <= angle_rad <= math.pi:
        return angle_rad
    return math.remainder(angle_rad, 2.0 * math.pi)


def airspeed(x_dot_m_s: float, z_dot_m_s: float) -> float:
    """``V = sqrt(x'^2 + z'^2)``, m/s (still air)."""
    return math.hypot(x_dot_m_s, z_dot_m_s)


def flight_path_angle(x_dot_m_s: float, z_dot_m_s: float) -> float:
    """``gamma = theta - alpha = atan2(z', x')`` (Eqs. 36-37), rad; 0 at zero airspeed."""
    return math.atan2(z_dot_m_s, x_dot_m_s)


def angle_of_attack(theta_rad: float, x_dot_m_s: float, z_dot_m_s: float) -> float:
    """``alpha = theta - atan2(z', x')``, wrapped to [-pi, pi], rad; theta at zero airspeed."""
    return wrap_angle(theta_rad - math.atan2(z_dot_m_s, x_dot_m_s))


def aero_acceleration(
    model: PointMass, theta_rad: float, x_dot_m_s: float, z_dot_m_s: float
) -> tuple[float, float, float, float, float]:
    """(L + D) / m of Eq. 38, m/s^2, with the alpha, CL and CD it used.

    ``(L + D)/m = rho V Sw / (2m) (-x' CD - z' CL, -z' CD + x' CL)``. Returns
    ``(ax, az, alpha, CL, CD)``.
    """
    alpha = angle_of_attack(theta_rad, x_dot_m_s, z_dot_m_s)
    cl, cd = model.section.lift_drag(alpha)
    k = model.aero_factor_per_m * math.hypot(x_dot_m_s, z_dot_m_s)
    return (
        k * (-x_dot_m_s * cd - z_dot_m_s * cl),
        k * (-z_dot_m_s * cd + x_dot_m_s * cl),
        alpha,
        cl,
        cd,
    )


def feedback_terms(
    model: PointMass,
    gains: TrajectoryGains,
    theta_rad: float,
    position_m: tuple[float, float],
    velocity_m_s: tuple[float, float],
    reference: PathSample,
) -> tuple[float, float, float, float, float]:
    """A and B of Eqs. 43-44, m/s^2, with the alpha, CL, CD they used.

    ``A = (rho V Sw / 2m)(-x' CD - z' CL) - xd'' + kd ex' + kp ex``,
    ``B = -g + (rho V Sw / 2m)(-z' CD + x' CL) - zd'' + kd ez' + kp ez``, e = actual - desired.
    """
    ax, az, alpha, cl, cd = aero_acceleration(model, theta_rad, *velocity_m_s)
    a_term, b_term = ab_terms(model.gravity_m_s2, ax, az, gains, position_m, velocity_m_s, reference)
    return a_term, b_term, alpha, cl, cd


SINK_LINEAR_BAND_M = 0.25  # above the path by less, the sink limit leaves the position term alone


def closing_bounds(gains: TrajectoryGains, zd_dot_m_s: float) -> tuple[float, float]:
    """The clip of z's position term ``(kp / kd) e``, m/s: ``-closing`` below the path, and
    above it ``closing`` narrowed so that the vehicle sinks no faster than the sink limit
    (``zd' - high >= -limit``), but never below the term of a :data:`SINK_LINEAR_BAND_M`
    error: where the path itself sinks near the limit or faster, the loop stays linear near
    it (else the error there would be left to the integral alone)."""
    closing = gains.closing_speed_limit_m_s
    band = gains.kp_per_s2 / gains.kd_per_s * SINK_LINEAR_BAND_M
    return -closing, min(closing, max(gains.sink_speed_limit_m_s + zd_dot_m_s, band))


def ab_terms(
    gravity_m_s2: float,
    aero_x_m_s2: float,
    aero_z_m_s2: float,
    gains: TrajectoryGains,
    position_m: tuple[float, float],
    velocity_m_s: tuple[float, float],
    reference: PathSample,
) -> tuple[float, float]:
    """Eqs. 43-44 given the aerodynamic acceleration (L + D)/m of Eq. 38, m/s^2."""
    x, z = position_m
    x_dot, z_dot = velocity_m_s
    xd, zd = reference.position_m
    xd_dot, zd_dot = reference.velocity_m_s
    xd_ddot, zd_ddot = reference.acceleration_m_s2
    kp, kd, cap = gains.kp_per_s2, gains.kd_per_s, gains.feedback_limit_m_s2
    closing, sink = gains.closing_speed_limit_m_s, gains.sink_speed_limit_m_s
    if closing == math.inf and sink == math.inf:
        fx = kd * (x_dot - xd_dot) + kp * (x - xd)
        fz = kd * (z_dot - zd_dot) + kp * (z - zd)
    else:
        # kd (e' + (kp/kd) e) with the position term, the speed at which an error closes, capped;
        # above the path, the vehicle sinks at z_d' - that term: no faster than the sink limit.
        k = kp / kd
        low, high = closing_bounds(gains, zd_dot)
        fx = kd * (x_dot - xd_dot + min(max(k * (x - xd), -closing), closing))
        fz = kd * (z_dot - zd_dot + min(max(k * (z - zd), low), high))
    if cap != math.inf:
        fx = min(max(fx, -cap), cap)
        fz = min(max(fz, -cap), cap)
    a_term = aero_x_m_s2 - xd_ddot + fx
    b_term = -gravity_m_s2 + aero_z_m_s2 - zd_ddot + fz
    return a_term, b_term


def thrust_and_pitch(mass_kg: float, a_term: float, b_term: float) -> tuple[float, float]:
    """Eqs. 45-46: ``T = m sqrt(A^2 + B^2)`` (N) and ``theta_c = atan2(-B, -A)`` (rad).

    The quadrant-correct form of the printed ``tan^-1(B/A)``: it makes
    ``T/m (cos theta_c, sin theta_c) = (-A, -B)``, Eq. 41.
    """
    return mass_kg * math.hypot(a_term, b_term), math.atan2(-b_term, -a_term)


def trajectory_command(
    model: PointMass,
    gains: TrajectoryGains,
    theta_rad: float,
    position_m: tuple[float, float],
    velocity_m_s: tuple[float, float],
    reference: PathSample,
) -> TrajectoryCommand:
    """Thrust and pitch command that make the tracking error obey Eq. 42, Eqs. 43-46.

    ``theta_rad`` is the measured pitch; position and velocity are the measured (x, z) state.
    """
    a_term, b_term, alpha, cl, cd = feedback_terms(
        model, gains, theta_rad, position_m, velocity_m_s, reference
    )
    thrust, pitch = thrust_and_pitch(model.mass_kg, a_term, b_term)
    return TrajectoryCommand(thrust, pitch, a_term, b_term, alpha, cl, cd)


def pitch_quaternion(theta_c_rad: float) -> quat.Quat:
    """Eq. 47: ``(0, sin(theta_c/2), 0, cos(theta_c/2))``, the pitch about body y from level."""
    return quat.from_axis_angle((0.0, 1.0, 0.0), theta_c_rad)


def desired_quaternion(theta_c_rad: float, heading_rad: float = 0.0) -> quat.Quat:
    """Eq. 47 turned to a heading: the scalar-last desired attitude relative to NED.

    ``compose(pitch(theta_c), heading(psi))``: the heading turn about NED down first, then the
    pitch about the body y axis it produced. theta_c = 0: level flight, nose toward psi, belly
    down; theta_c = pi/2: :func:`tailsitter.quaternion.vertical` (psi). With psi = 0 this is
    Eq. 47 as printed.
    """
    return quat.compose(pitch_quaternion(theta_c_rad), quat.from_axis_angle((0.0, 0.0, 1.0), heading_rad))


# --- the 6-DOF policy ---------------------------------------------------------------------


PITCH_WINDOW_RAD = 0.5  # how far from the previous command a new one is looked for
PITCH_ENVELOPE_RAD = (-math.pi / 6.0, 2.0 * math.pi / 3.0)  # commands stay in [-30, 120] deg


def consistent_command(
    model: PointMass,
    gains: TrajectoryGains,
    position_m: tuple[float, float],
    velocity_m_s: tuple[float, float],
    reference: PathSample,
    guess_rad: float,
) -> TrajectoryCommand:
    """Eqs. 43-46 with CL and CD at the pitch they command: the root of
    ``theta_c(theta) = theta`` nearest ``guess_rad`` (the previous command).

    The paper evaluates CL and CD at the measured pitch. Sampled at a control rate that loop
    has a gain ``|d theta_c / d theta|`` of ~750 in cruise and is unstable unless
    ``a h |d theta_c / d theta| < 2`` (a control period under 0.3 ms at a = 10/s). Solving for
    the self-consistent pitch instead removes the algebraic loop: it is the command Eq. 41 asks
    for once the attitude loop has reached it. In hover (no aerodynamic force) it is the paper's
    command.

    Decisions for a vehicle that flies (the point mass of Eq. 39 would not care): the root is
    looked for only within ``PITCH_WINDOW_RAD`` of the previous command, bracketed outward then
    bisected to 1e-10 rad; without one there (the generator asks for thrust pointing backwards
    when the path decelerates faster than the wing's drag can, Eq. 41 with A > 0 at high L/D)
    the window's end nearer to consistency is taken; and the command is clamped to
    ``PITCH_ENVELOPE_RAD``. Both keep the attitude command continuous.
    """

    def residual(theta: float) -> tuple[float, TrajectoryCommand]:
        command = trajectory_command(model, gains, theta, position_m, velocity_m_s, reference)
        return wrap_angle(command.pitch_command_rad - theta), command

    low, high = PITCH_ENVELOPE_RAD

    def clamped(command: TrajectoryCommand, theta: float) -> TrajectoryCommand:
        return dataclasses.replace(command, pitch_command_rad=min(max(theta, low), high))

    g0, command0 = residual(guess_rad)
    if g0 == 0.0:
        return clamped(command0, command0.pitch_command_rad)
    direction = 1.0 if g0 > 0.0 else -1.0
    lo, g_lo = guess_rad, g0
    step = 1e-3
    while True:
        step = min(step, PITCH_WINDOW_RAD)
        hi = guess_rad + direction * step
        g_hi, command = residual(hi)
        if g_hi == 0.0:
            return clamped(command, hi)
        if (g_hi > 0.0) != (g_lo > 0.0):
            break
        lo, g_lo = hi, g_hi
        if step >= PITCH_WINDOW_RAD:
            return clamped(command, hi)  # no consistent pitch within the window: go to its end
        step *= 2.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        g_mid, command = residual(mid)
        if (g_mid > 0.0) == (g_lo > 0.0):
            lo, g_lo = mid, g_mid
        else:
            hi = mid
        if abs(hi - lo) < 1e-10:
            break
    return clamped(command, command.pitch_command_rad)


# --- the generator on the plant's own aerodynamics (the 6-DOF flight) ----------------------
#
# The point mass above inverts a wing that only makes lift and drag. The MuJoCo plant's wing
# (tailsitter.aero.segments) also pitches, and its elevons, the paper's Eqs. 13-14, are as
# much a force as a moment: 13 N of belly-ward force per N m of pitching moment in hover,
# 7 N per N m in the 10 m/s cruise. Trimming the moment therefore moves the vehicle. The
# functions below solve Eqs. 43-46 with the strip model's loads at the commanded attitude,
# the elevons at the deflection that trims the pitching moment there, with their force.


@dataclasses.dataclass(frozen=True, slots=True)
class StripCommand:
    """Eqs. 43-46 solved with the strip model's trimmed loads (:func:`strip_command`).

    ``pitch_command_rad`` is the self-consistent pitch, ``thrust_n`` Eq. 45's thrust there
    (N, unclamped), ``elevator_trim_rad`` the deflection that trims the pitching moment at
    that attitude (within the throw), ``pitching_moment_n_m`` the moment left (N m, nonzero
    only where the trim saturates); ``consistent`` is False when no root lay within the
    window and the bounds (the command is then the least inconsistent pitch tried).
    """

    thrust_n: float
    pitch_command_rad: float
    elevator_trim_rad: float
    pitching_moment_n_m: float
    alpha_rad: float
    a_term: float
    b_term: float
    consistent: bool


def plane_loads(
    aero: SegmentModel,
    theta_rad: float,
    x_dot_m_s: float,
    z_dot_m_s: float,
    thrust_n: float,
    delta_e_rad: float,
) -> tuple[float, float, float]:
    """Body-axis force (Fx along the nose, Fz toward the belly, N) and pitching moment My (N m)
    of the strip model on a vehicle pitched ``theta_rad`` in the longitudinal plane, wings
    level, not rotating, moving at (x', z') (z up) in still air, both elevons at
    ``delta_e_rad``.

    In the plane the nose is ``(cos theta, sin theta)`` and the belly ``(sin theta, -cos theta)``,
    so the body velocity is ``u = x' cos theta + z' sin theta``, ``w = x' sin theta - z' cos theta``.
    """
    c, s = math.cos(theta_rad), math.sin(theta_rad)
    u = x_dot_m_s * c + z_dot_m_s * s
    w = x_dot_m_s * s - z_dot_m_s * c
    fx, _, fz, _, my, _ = segment_wrench(
        aero, (u, 0.0, w), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), thrust_n, (delta_e_rad, delta_e_rad, 0.0)
    )
    return fx, fz, my


STRIP_ROOT_TOLERANCE_N = 1e-6  # residual force at the consistent pitch
ELEVATOR_STEP_RAD = 0.01  # the elevator step of the moment slope (the loads are affine in it)
_Carried = tuple[float, float, float]  # thrust (N), elevator trim (rad), moment left (N m)


def trimmed_loads(
    aero: SegmentModel,
    theta_rad: float,
    x_dot_m_s: float,
    z_dot_m_s: float,
    thrust_n: float,
    elevator_limit_rad: float,
    elevator_force_share: float = 1.0,
) -> tuple[float, float, float, float]:
    """:func:`plane_loads` with the elevons at the deflection that zeroes the pitching moment.

    Returns ``(Fx, Fz, delta_e, My)``: the body force (N) with ``elevator_force_share`` of the
    trim deflection's own force (1: the plant's; 0: the elevons as pure moment generators),
    the trim deflection (rad, within ``+-elevator_limit_rad``) and the moment left over (N m,
    nonzero only where the trim saturates). Every strip's load is affine in the deflection
    (:mod:`tailsitter.aero.segments`: the flap increments are linear in it at any alpha), so
    two evaluations give the trim exactly.
    """
    fx0, fz0, my0 = plane_loads(aero, theta_rad, x_dot_m_s, z_dot_m_s, thrust_n, 0.0)
    fx1, fz1, my1 = plane_loads(aero, theta_rad, x_dot_m_s, z_dot_m_s, thrust_n, ELEVATOR_STEP_RAD)
    slope = (my1 - my0) / ELEVATOR_STEP_RAD
    de = -my0 / slope if slope < 0.0 else 0.0
    de = min(max(de, -elevator_limit_rad), elevator_limit_rad)
    k = elevator_force_share * de / ELEVATOR_STEP_RAD
    return fx0 + k * (fx1 - fx0), fz0 + k * (fz1 - fz0), de, my0 + slope * de


def _pitch_root(
    residual: Callable[[float], tuple[float, _Carried]],
    guess_rad: float,
    first_step_rad: float,
    window_rad: float,
    bounds_rad: tuple[float, float],
) -> tuple[float, _Carried, bool]:
    """The root of ``residual(theta)[0]`` reached from ``guess_rad`` by stepping toward it.

    ``residual`` returns the quantity to zero, signed so that a positive value means "pitch
    up", and the values to carry along for the root. Steps from ``first_step_rad``, doubling,
    bracket the root within ``window_rad`` of the guess and within ``bounds_rad``; Illinois
    regula falsi then refines it. Without a bracket, the pitch with the smallest residual
    seen is returned, with False (a command that moves as little as it can toward the root).
    """
    low, high = bounds_rad
    guess_rad = min(max(guess_rad, low), high)
    r0, carried0 = residual(guess_rad)
    if abs(r0) <= STRIP_ROOT_TOLERANCE_N:
        return guess_rad, carried0, True
    direction = 1.0 if r0 > 0.0 else -1.0
    end = min(guess_rad + window_rad, high) if direction > 0.0 else max(guess_rad - window_rad, low)
    if end == guess_rad:
        return guess_rad, carried0, False  # against a bound with the root beyond it
    a, fa = guess_rad, r0
    best = (abs(r0), guess_rad, carried0)
    step = max(first_step_rad, 1e-4)
    while True:
        b = guess_rad + direction * step
        b = min(b, end) if direction > 0.0 else max(b, end)
        fb, carried = residual(b)
        if (fb > 0.0) != (fa > 0.0) or abs(fb) <= STRIP_ROOT_TOLERANCE_N:
            break
        if abs(fb) < best[0]:
            best = (abs(fb), b, carried)
        a, fa = b, fb
        if b == end:
            return best[1], best[2], False
        step *= 2.0
    root, side = b, 0
    for _ in range(40):
        if abs(fb) <= STRIP_ROOT_TOLERANCE_N or abs(b - a) < 1e-9:
            break
        c = (fa * b - fb * a) / (fa - fb)
        fc, carried = residual(c)
        root = c
        if abs(fc) <= STRIP_ROOT_TOLERANCE_N:
            break
        a, fa, b, fb, side = illinois_step(a, fa, b, fb, side, c, fc)
    return root, carried, True


def strip_command(
    aero: SegmentModel,
    mass_kg: float,
    gravity_m_s2: float,
    gains: TrajectoryGains,
    position_m: tuple[float, float],
    velocity_m_s: tuple[float, float],
    reference: PathSample,
    guess_rad: float,
    thrust_guess_n: float,
    *,
    elevator_limit_rad: float,
    elevator_force_share: float = 1.0,
    first_step_rad: float = 2e-3,
    window_rad: float = PITCH_WINDOW_RAD,
    pitch_bounds_rad: tuple[float, float] = PITCH_ENVELOPE_RAD,
    forward_accel_floor_m_s2: float = -math.inf,
    known_force_n: tuple[float, float] = (0.0, 0.0),
) -> StripCommand:
    """Thrust and pitch such that thrust plus the trimmed strip model give Eq. 41's acceleration.

    Eq. 41 asks ``T (cos theta, sin theta) + F_aero / m = (-A, -B)``, A and B the feedback
    terms of Eqs. 43-44 without their aerodynamic part. Resolved in body axes, the
    aerodynamic force must supply the component across the nose by itself,
    ``r(theta) = Fz(theta) - m (-A, -B) . (sin theta, -cos theta) = 0``, and the thrust the
    rest, ``T = m (-A, -B) . (cos theta, sin theta) - Fx`` (Eq. 45). The loads are
    :func:`trimmed_loads` (elevons trimming the moment at that attitude, with
    ``elevator_force_share`` of their force) at ``thrust_guess_n``: the slipstream of the last
    command, the thrust's effect on the loads converging across ticks.

    The root is the one :func:`consistent_command` picks, for the same reason: from the
    previous command ``guess_rad``, step toward it (``r > 0``: the wing falls short across the
    nose, pitch up) within ``pitch_bounds_rad`` (:func:`_pitch_root`). A root so reached has
    ``dr/dtheta < 0``: the pitch loop is attracted to it.

    ``forward_accel_floor_m_s2`` bounds the acceleration asked along x from below (a speed
    floor); ``known_force_n`` (plane x, z, N) is a force acting besides thrust and the modelled
    loads, which thrust and pitch then make up for. Where the root needs negative thrust
    (braking harder than the drag can), the thrust is set to zero and the pitch solves the
    vertical component alone: height is kept, the braking falls short.
    """
    x_dot, z_dot = velocity_m_s
    a_term, b_term = ab_terms(gravity_m_s2, 0.0, 0.0, gains, position_m, velocity_m_s, reference)
    a_term = min(a_term, -forward_accel_floor_m_s2)  # the acceleration asked along x is -A
    # Thrust plus aerodynamic force needed, N, less a force known from elsewhere.
    need_x = -mass_kg * a_term - known_force_n[0]
    need_z = -mass_kg * b_term - known_force_n[1]
    limit, share = elevator_limit_rad, elevator_force_share
    bounds = (
        max(pitch_bounds_rad[0], PITCH_ENVELOPE_RAD[0]),
        min(pitch_bounds_rad[1], PITCH_ENVELOPE_RAD[1]),
    )

    def across(theta: float) -> tuple[float, _Carried]:
        fx, fz, de, my = trimmed_loads(aero, theta, x_dot, z_dot, thrust_guess_n, limit, share)
        c, s = math.cos(theta), math.sin(theta)
        return fz - (need_x * s - need_z * c), (need_x * c + need_z * s - fx, de, my)

    root, (thrust, trim, moment), consistent = _pitch_root(
        across, guess_rad, first_step_rad, window_rad, bounds
    )
    if thrust < 0.0:

        def vertical(theta: float) -> tuple[float, _Carried]:
            fx, fz, de, my = trimmed_loads(aero, theta, x_dot, z_dot, 0.0, limit, share)
            up = fx * math.sin(theta) - fz * math.cos(theta)  # the aerodynamic force's z part
            return need_z - up, (0.0, de, my)

        root, (thrust, trim, moment), consistent = _pitch_root(
            vertical, guess_rad, first_step_rad, window_rad, bounds
        )
    return StripCommand(
        thrust_n=thrust,
        pitch_command_rad=root,
        elevator_trim_rad=trim,
        pitching_moment_n_m=moment,
        alpha_rad=angle_of_attack(root, x_dot, z_dot),
        a_term=a_term,
        b_term=b_term,
        consistent=consistent,
    )
