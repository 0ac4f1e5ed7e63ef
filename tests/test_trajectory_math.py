"""The trajectory generator, Eqs. 38-47, against closed forms and hand-computed equilibria.

Tolerances of 1e-9 and tighter are floating-point rounding: the code and the test evaluate the
same closed form in a different order. Every looser tolerance says why where it is used.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tailsitter import VehicleParams
from tailsitter import quaternion as quat
from tailsitter.aero.sections import SheldahlKlimasSection
from tailsitter.control.trajectory import (
    PointMass,
    TrajectoryGains,
    ab_terms,
    aero_acceleration,
    angle_of_attack,
    desired_quaternion,
    feedback_terms,
    pitch_quaternion,
    thrust_and_pitch,
    trajectory_command,
)
from tailsitter.paths import PathSample

GAINS = TrajectoryGains(kp_per_s2=6.25, kd_per_s=5.0)


@pytest.fixture(scope="module")
def model(pogo: VehicleParams) -> PointMass:
    return PointMass.from_vehicle(pogo, SheldahlKlimasSection.from_data(3.6e5))


def _at(
    position: tuple[float, float],
    velocity: tuple[float, float],
    acceleration: tuple[float, float] = (0.0, 0.0),
) -> PathSample:
    return PathSample(0.0, position, velocity, acceleration, (0.0, 0.0))


def test_hover_at_rest_needs_the_weight_straight_up(model: PointMass) -> None:
    # V = 0: no aerodynamic force whatever alpha, so T = m g and theta_c = pi/2 exactly.
    for theta in (0.3, math.pi / 2, 2.5):
        cmd = trajectory_command(model, GAINS, theta, (3.0, 7.0), (0.0, 0.0), _at((3.0, 7.0), (0.0, 0.0)))
        assert cmd.thrust_n == pytest.approx(0.35 * 9.81, rel=1e-15)
        assert cmd.pitch_command_rad == pytest.approx(math.pi / 2, abs=1e-15)


def test_hover_position_error_tilts_the_thrust_back(model: PointMass) -> None:
    # 0.2 m ahead of the target (e = actual - desired > 0): A = kp e, B = -g, so the thrust
    # (-A, -B) m leans back: T = m sqrt((kp e)^2 + g^2), theta_c = atan2(g, -kp e) > pi/2.
    cmd = trajectory_command(model, GAINS, math.pi / 2, (0.2, 0.0), (0.0, 0.0), _at((0.0, 0.0), (0.0, 0.0)))
    assert cmd.thrust_n == pytest.approx(0.35 * math.hypot(6.25 * 0.2, 9.81), rel=1e-14)
    assert cmd.pitch_command_rad == pytest.approx(math.atan2(9.81, -6.25 * 0.2), rel=1e-14)
    assert cmd.pitch_command_rad > math.pi / 2
    # 0.1 m too high: less thrust than the weight, still straight up.
    high = trajectory_command(model, GAINS, math.pi / 2, (0.0, 0.1), (0.0, 0.0), _at((0.0, 0.0), (0.0, 0.0)))
    assert high.thrust_n == pytest.approx(0.35 * (9.81 - 6.25 * 0.1), rel=1e-14)


def test_vertical_climb_and_descent_by_hand(model: PointMass) -> None:
    rho, area, m, g = 1.225, 0.2387, 0.35, 9.81
    w = 0.4
    # Climbing nose up, alpha = 0: no lift, drag 1/2 rho w^2 S CD(0) down; CD(0) = 0.0079.
    climb = trajectory_command(model, GAINS, math.pi / 2, (0.0, 5.0), (0.0, w), _at((0.0, 5.0), (0.0, w)))
    assert climb.alpha_rad == pytest.approx(0.0, abs=1e-15)
    assert climb.thrust_n == pytest.approx(m * g + 0.5 * rho * w * w * area * 0.0079, rel=1e-12)
    assert climb.pitch_command_rad == pytest.approx(math.pi / 2, abs=1e-15)
    # Descending nose up the flow comes from the tail, alpha = 180 deg: CD(180) = 0.025 up.
    down = trajectory_command(model, GAINS, math.pi / 2, (0.0, 5.0), (0.0, -w), _at((0.0, 5.0), (0.0, -w)))
    assert abs(down.alpha_rad) == pytest.approx(math.pi, abs=1e-15)
    assert down.thrust_n == pytest.approx(m * g - 0.5 * rho * w * w * area * 0.025, rel=1e-12)
    assert down.pitch_command_rad == pytest.approx(math.pi / 2, abs=1e-12)


def _level_trim(model: PointMass, speed: float) -> tuple[float, float]:
    """(alpha, thrust) of steady level flight from the force balance, by bisection.

    T sin a + q S CL(a) = m g and T cos a = q S CD(a): with gamma = 0, theta = alpha.
    """
    qs = 0.5 * model.air_density_kg_m3 * speed**2 * model.wing_area_m2
    weight = model.mass_kg * model.gravity_m_s2
    s = model.section

    def residual(a: float) -> float:
        return qs * s.cd(a) * math.tan(a) + qs * s.cl(a) - weight

    lo, hi = 0.0, math.radians(9.0)  # the attached branch, below the lift maximum
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if residual(mid) < 0 else (lo, mid)
    a = 0.5 * (lo + hi)
    return a, qs * s.cd(a) / math.cos(a)


def test_level_unaccelerated_flight_is_a_fixed_point(model: PointMass) -> None:
    alpha, thrust = _level_trim(model, 10.0)
    assert math.degrees(alpha) == pytest.approx(2.13, abs=0.01)  # CL 0.235 at 0.11 per deg
    cmd = trajectory_command(model, GAINS, alpha, (50.0, 30.0), (10.0, 0.0), _at((50.0, 30.0), (10.0, 0.0)))
    # At the trim pitch the generator asks for that pitch and the trim thrust (Eqs. 41, 45).
    # The bisection's alpha is exact to rounding, which d theta_c / d theta (~ -750) amplifies.
    assert cmd.pitch_command_rad == pytest.approx(alpha, abs=1e-9)
    assert cmd.thrust_n == pytest.approx(thrust, rel=1e-7)
    # Lift carries the weight, the thrust is the drag: q S CD at 2.13 deg, CD read linearly
    # between the table's 0.0084 (2 deg) and 0.0089 (3 deg); 1% for PCHIP vs a straight line.
    qs = 0.5 * 1.225 * 10.0**2 * 0.2387
    assert cmd.thrust_n == pytest.approx(qs * (0.0084 + 0.13 * 0.0005), rel=0.01)


def test_pitch_loop_gain_in_cruise_is_lift_slope_over_drag(model: PointMass) -> None:
    """d theta_c / d theta ~ -q S CL_alpha / T (trajectory.py's stiffness note)."""
    alpha, thrust = _level_trim(model, 10.0)
    ref = _at((0.0, 0.0), (10.0, 0.0))
    d = 1e-6
    up = trajectory_command(model, GAINS, alpha + d, (0.0, 0.0), (10.0, 0.0), ref).pitch_command_rad
    dn = trajectory_command(model, GAINS, alpha - d, (0.0, 0.0), (10.0, 0.0), ref).pitch_command_rad
    gain = (up - dn) / (2 * d)
    qs = 0.5 * 1.225 * 100.0 * 0.2387
    # The data's slope at 2 deg is 0.11 per deg; the estimate ignores the drag slope: 2%.
    assert gain == pytest.approx(-qs * 0.11 * 180 / math.pi / thrust, rel=0.02)
    assert gain < -700.0


def test_braking_beyond_the_drag_asks_for_reversed_thrust(model: PointMass) -> None:
    # At the cruise trim the drag decelerates 0.124 N / 0.35 kg = 0.35 m/s^2; asking for
    # 0.5 m/s^2 leaves -A < 0: thrust backwards, theta_c beyond 90 deg (the paths.py note).
    alpha, _ = _level_trim(model, 10.0)
    ref = _at((0.0, 0.0), (10.0, 0.0), (-0.5, 0.0))
    cmd = trajectory_command(model, GAINS, alpha, (0.0, 0.0), (10.0, 0.0), ref)
    assert abs(cmd.pitch_command_rad) > math.pi / 2


def test_eq_41_thrust_vector_is_minus_a_minus_b() -> None:
    rng = np.random.default_rng(3)
    for a_term, b_term in rng.normal(0.0, 5.0, (50, 2)):
        thrust, theta_c = thrust_and_pitch(0.35, a_term, b_term)
        assert thrust / 0.35 * math.cos(theta_c) == pytest.approx(-a_term, abs=1e-12)
        assert thrust / 0.35 * math.sin(theta_c) == pytest.approx(-b_term, abs=1e-12)


def test_printed_eq_46_is_off_by_pi() -> None:
    # Hover: A = 0-, B = -g. The printed tan^-1(B/A) gives -pi/2 (nose down); atan2 gives pi/2.
    _, theta_c = thrust_and_pitch(1.0, -1e-12, -9.81)
    assert theta_c == pytest.approx(math.pi / 2, abs=1e-12)
    assert math.atan(-9.81 / -1e-12) == pytest.approx(math.pi / 2, abs=1e-12)
    _, theta_c = thrust_and_pitch(1.0, 1e-12, -9.81)
    assert math.atan(-9.81 / 1e-12) == pytest.approx(-math.pi / 2, abs=1e-12)  # printed: wrong
    assert theta_c == pytest.approx(math.pi / 2, abs=1e-12)


def test_eq_42_error_dynamics_with_instant_pitch(model: PointMass) -> None:
    """With theta = theta_c, the plant (Eq. 39) gives e'' = -kd e' - kp e exactly (Eq. 42).

    theta_c depends on theta through CL, CD; iterate to the fixed point first (in vertical
    climb-like states the iteration contracts).
    """
    rng = np.random.default_rng(11)
    for _ in range(20):
        pos = (float(rng.normal(0.0, 0.3)), float(rng.normal(0.0, 0.3)))
        vel = (float(rng.normal(0.0, 0.3)), float(rng.uniform(0.3, 1.0)))
        ref = _at((0.0, 0.0), (0.0, 0.6), (0.1, -0.05))
        theta = math.pi / 2
        for _ in range(100):
            theta = trajectory_command(model, GAINS, theta, pos, vel, ref).pitch_command_rad
        cmd = trajectory_command(model, GAINS, theta, pos, vel, ref)
        ax, az, *_ = aero_acceleration(model, theta, *vel)
        # Eq. 39 written out here.
        xdd = ax + cmd.thrust_n / 0.35 * math.cos(theta)
        zdd = az - 9.81 + cmd.thrust_n / 0.35 * math.sin(theta)
        ex, ez = pos[0] - 0.0, pos[1] - 0.0
        evx, evz = vel[0] - 0.0, vel[1] - 0.6
        assert xdd - 0.1 == pytest.approx(-5.0 * evx - 6.25 * ex, abs=1e-9)
        assert zdd + 0.05 == pytest.approx(-5.0 * evz - 6.25 * ez, abs=1e-9)


def test_aerodynamic_force_vanishes_at_rest_and_grows_as_v_squared(model: PointMass) -> None:
    for theta in (0.0, 1.0, -2.0):
        ax, az, alpha, _, _ = aero_acceleration(model, theta, 0.0, 0.0)
        assert (ax, az) == (0.0, 0.0)
        assert alpha == pytest.approx(theta, abs=1e-15)  # atan2(0, 0) = 0: alpha = theta
    # Along a fixed direction, (L + D)/m = rho S V^2 / (2m) (CL, CD) rotated: quadruples
    # with twice the speed.
    one = np.hypot(*aero_acceleration(model, 0.3, 0.6, 0.8)[:2])
    two = np.hypot(*aero_acceleration(model, 0.3, 1.2, 1.6)[:2])
    assert two == pytest.approx(4 * one, rel=1e-12)


def test_angle_of_attack_is_wrapped() -> None:
    assert angle_of_attack(math.pi / 2, 0.0, -1.0) == pytest.approx(math.pi, abs=1e-15)
    assert angle_of_attack(3.0, -1.0, -0.1) == pytest.approx(3.0 - math.atan2(-0.1, -1.0) - 2 * math.pi)
    for theta in np.linspace(-7, 7, 50):
        assert -math.pi <= angle_of_attack(float(theta), 0.3, -0.9) <= math.pi


@pytest.mark.parametrize("heading", [0.0, 0.7, math.pi / 2, -2.0, math.pi])
def test_eq_47_at_pi_over_2_is_the_vertical_attitude(heading: float) -> None:
    q = desired_quaternion(math.pi / 2, heading)
    expected = quat.vertical(heading)
    assert quat.shortest(q) == pytest.approx(quat.shortest(expected), abs=1e-15)


@pytest.mark.parametrize(("theta", "heading"), [(0.0, 0.0), (0.3, 0.0), (0.3, 1.1), (1.2, -2.5), (2.0, 0.4)])
def test_eq_47_points_the_nose_and_belly(theta: float, heading: float) -> None:
    """Nose at pitch theta toward the heading; belly down in level flight, toward the heading
    in hover (the vertical attitude of Eq. 28), in NED components."""
    r = quat.body_to_ned(desired_quaternion(theta, heading))
    ch, sh = math.cos(heading), math.sin(heading)
    nose = (math.cos(theta) * ch, math.cos(theta) * sh, -math.sin(theta))
    belly = (math.sin(theta) * ch, math.sin(theta) * sh, math.cos(theta))
    right_wing = (-sh, ch, 0.0)
    assert r @ [1.0, 0.0, 0.0] == pytest.approx(nose, abs=1e-14)
    assert r @ [0.0, 0.0, 1.0] == pytest.approx(belly, abs=1e-14)
    assert r @ [0.0, 1.0, 0.0] == pytest.approx(right_wing, abs=1e-14)


def test_eq_47_as_printed_without_heading() -> None:
    for theta in (0.0, 0.4, math.pi / 2, 1.9):
        printed = (0.0, math.sin(theta / 2), 0.0, math.cos(theta / 2))
        assert pitch_quaternion(theta) == pytest.approx(printed, abs=1e-15)
        assert desired_quaternion(theta) == pytest.approx(printed, abs=1e-15)
    assert desired_quaternion(0.0) == pytest.approx(quat.IDENTITY, abs=1e-15)  # level, nose north


def test_feedback_terms_by_hand(model: PointMass) -> None:
    # Eqs. 43-44 written out with the section's own CL, CD at alpha = theta - gamma.
    theta, pos, vel = 0.5, (1.0, 2.0), (3.0, 1.0)
    ref = _at((0.8, 2.3), (2.5, 1.2), (0.2, -0.1))
    a_term, b_term, alpha, cl, cd = feedback_terms(model, GAINS, theta, pos, vel, ref)
    assert alpha == pytest.approx(theta - math.atan2(1.0, 3.0), abs=1e-15)
    k = 1.225 * math.hypot(*vel) * 0.2387 / (2 * 0.35)
    assert cl == model.section.cl(alpha)
    assert a_term == pytest.approx(k * (-3 * cd - 1 * cl) - 0.2 + 5.0 * 0.5 + 6.25 * 0.2, rel=1e-14)
    assert b_term == pytest.approx(-9.81 + k * (-1 * cd + 3 * cl) + 0.1 + 5.0 * -0.2 + 6.25 * -0.3, rel=1e-14)


def test_the_sink_limit_narrows_only_the_downward_closing() -> None:
    """Nose-up gains (0.64, 1.6) closing at 1 m/s, sinking at most 0.78 m/s, the path sinking
    at 0.4 m/s: 5 m above it (k e = 0.4 * 5 = 2 m/s, clipped) the z term is
    kd (z' - zd' + min(1, 0.78 - 0.4)) = 0 at z' = -0.78 m/s, the limit; 5 m below it, the
    climb closes at the full 1 m/s; x is untouched. Without the limit, 5 m above closes at 1.4.
    """
    gains = TrajectoryGains(0.64, 1.6, closing_speed_limit_m_s=1.0, sink_speed_limit_m_s=0.78)
    ref = _at((0.0, 10.0), (0.0, -0.4))
    _, b_above = ab_terms(0.0, 0.0, 0.0, gains, (0.0, 15.0), (0.0, -0.78), ref)
    assert b_above == pytest.approx(0.0, abs=1e-15)
    _, b_below = ab_terms(0.0, 0.0, 0.0, gains, (0.0, 5.0), (0.0, 0.6), ref)
    assert b_below == pytest.approx(0.0, abs=1e-15)  # 0.6 = -0.4 + 1.0
    a_term, _ = ab_terms(0.0, 0.0, 0.0, gains, (3.0, 10.0), (-1.0, -0.4), ref)
    assert a_term == pytest.approx(0.0, abs=1e-15)  # x closes at 1 m/s both ways
    unlimited = TrajectoryGains(0.64, 1.6, closing_speed_limit_m_s=1.0)
    _, b_free = ab_terms(0.0, 0.0, 0.0, unlimited, (0.0, 15.0), (0.0, -1.4), ref)
    assert b_free == pytest.approx(0.0, abs=1e-15)
    # The path sinking faster than the limit is followed, an error above it closed no faster
    # than a 0.25 m one in the linear range: at 0.4 * 0.25 = 0.1 m/s.
    steep = _at((0.0, 10.0), (0.0, -1.0))
    _, b_steep = ab_terms(0.0, 0.0, 0.0, gains, (0.0, 15.0), (0.0, -1.1), steep)
    assert b_steep == pytest.approx(0.0, abs=1e-15)
    _, b_near = ab_terms(0.0, 0.0, 0.0, gains, (0.0, 10.2), (0.0, -1.0), steep)
    assert b_near == pytest.approx(1.6 * 0.4 * 0.2, rel=1e-12)  # linear: kp e


def test_gains_and_model_are_validated(pogo: VehicleParams) -> None:
    with pytest.raises(ValueError, match="kp and kd must be positive"):
        TrajectoryGains(0.0, 1.0)
    with pytest.raises(ValueError, match="sink speed limit must be positive"):
        TrajectoryGains(0.64, 1.6, sink_speed_limit_m_s=0.0)
    # s^3 + kd s^2 + kp s + ki is Hurwitz iff ki < kp kd (all positive): 0.64 * 1.6 = 1.024.
    TrajectoryGains(0.64, 1.6, ki_per_s3=1.02)
    with pytest.raises(ValueError, match="ki must lie in"):
        TrajectoryGains(0.64, 1.6, ki_per_s3=1.03)
    with pytest.raises(ValueError, match="ki must lie in"):
        TrajectoryGains(0.64, 1.6, ki_per_s3=-0.1)
    with pytest.raises(ValueError, match="mass_kg"):
        PointMass(0.0, 0.2, 1.2, 9.8, SheldahlKlimasSection.from_data())
