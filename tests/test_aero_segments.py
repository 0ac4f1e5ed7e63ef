"""The full-envelope segmented model: the jet's momentum bounds on the control surfaces and
the wing, the swirl, continuity, symmetry, damping, flat-plate limits and level-flight trim."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tailsitter import VehicleParams
from tailsitter.aero.hover import elevons_from_aileron_elevator, propeller_torque
from tailsitter.aero.sections import section_curves
from tailsitter.aero.segments import NO_SURFACE, SegmentModel, control_moments, segment_wrench
from tailsitter.aero.trim import trim_level_flight
from tailsitter.control.attitude import control_effectiveness, tail_first_sink_limit

ZERO = (0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def model(pogo: VehicleParams) -> SegmentModel:
    return SegmentModel.from_vehicle(pogo, section_curves("naca0012"))


def _trapezoid_area(root: float, tip: float, semispan: float, s0: float, s1: float) -> float:
    """Area of a linearly tapered strip between stations s0 and s1 (one side), by hand."""
    c0 = root + (tip - root) * s0 / semispan
    c1 = root + (tip - root) * s1 / semispan
    return (c0 + c1) / 2 * (s1 - s0)


def _jet_radius(p: VehicleParams) -> float:
    return p.propeller.diameter_m / (2 * math.sqrt(2))  # far wake, momentum theory


def _beyond(radius: float, d: float) -> float:
    """Area of the circle of ``radius`` beyond a chord at ``d`` from its centre (textbook
    circular segment), m^2."""
    return radius**2 * math.acos(d / radius) - d * math.sqrt(radius**2 - d**2)


def _hover_slopes(model: SegmentModel, thrust: float) -> dict[str, float]:
    """Per-radian loads of each channel hovering still at ``thrust``."""
    base = segment_wrench(model, ZERO, ZERO, ZERO, thrust, ZERO)
    h = 0.01
    out = {}
    for name, deflections, axis in (
        ("aileron_mx", (*elevons_from_aileron_elevator(h, 0.0), 0.0), 3),
        ("elevator_fz", (*elevons_from_aileron_elevator(0.0, h), 0.0), 2),
        ("elevator_my", (*elevons_from_aileron_elevator(0.0, h), 0.0), 4),
        ("rudder_fy", (0.0, 0.0, h), 1),
        ("rudder_mz", (0.0, 0.0, h), 5),
    ):
        out[name] = (segment_wrench(model, ZERO, ZERO, ZERO, thrust, deflections)[axis] - base[axis]) / h
    return out


# --- the control surfaces in the jet -----------------------------------------------------


def test_surface_forces_respect_the_jets_momentum(pogo: VehicleParams, model: SegmentModel) -> None:
    """Hovering at trim thrust, the jet carries a momentum flux equal to the thrust (far wake,
    T = rho Aw Vs^2). A surface that turns it by delta pushes it sideways by at most T delta:
    the elevator's and the rudder's force per radian are no more than T. Each is exactly the
    share of the jet's cross-section its surfaces span (they turn their slabs fully, being
    longer than the jet is thick): the elevons from y_i to the jet's edge on both sides, the
    rudder from its inner edge to the edge on both fins, circular segments by hand."""
    thrust = pogo.weight_n
    slopes = _hover_slopes(model, thrust)
    assert abs(slopes["elevator_fz"]) <= thrust
    assert abs(slopes["rudder_fy"]) <= thrust
    radius = _jet_radius(pogo)
    jet = math.pi * radius**2
    elevons = 2 * _beyond(radius, pogo.elevons.inner_m) / jet
    rudder = 2 * _beyond(radius, pogo.rudder.inner_m) / jet
    # Signs: +delta_e pushes the belly side (Fz < 0), +delta_r the tail to the left (Fy < 0).
    assert slopes["elevator_fz"] == pytest.approx(-thrust * elevons, rel=1e-9)
    assert slopes["rudder_fy"] == pytest.approx(-thrust * rudder, rel=1e-9)
    assert (elevons, rudder) == pytest.approx((0.650, 0.947), abs=1e-3)


def test_surface_forces_act_at_the_surfaces(pogo: VehicleParams, model: SegmentModel) -> None:
    """The jet is turned at the flap: each surface's force acts at its own quarter chord, 3/4 of
    its chord ahead of the trailing edge, so the pitching and yawing slopes are force times
    that arm; the aileron's is each elevon's half of the elevator force at its strip's middle,
    (y_i + R) / 2. These are the full model's hover control derivatives."""
    thrust = pogo.weight_n
    s = _hover_slopes(model, thrust)
    x_elevon = pogo.wing.trailing_edge_x_m + 0.75 * pogo.elevons.chord_m
    x_rudder = pogo.tail.trailing_edge_x_m + 0.75 * pogo.rudder.chord_m
    assert s["elevator_my"] == pytest.approx(-x_elevon * s["elevator_fz"], rel=1e-9)  # My = -x Fz
    assert s["rudder_mz"] == pytest.approx(x_rudder * s["rudder_fy"], rel=1e-9)  # Mz = x Fy
    y_mid = (pogo.elevons.inner_m + _jet_radius(pogo)) / 2
    assert s["aileron_mx"] == pytest.approx(y_mid * s["elevator_fz"], rel=1e-9)  # Mx = y Fz
    # The same three slopes as the attitude loops see them (control_moments).
    _, slopes, force = control_moments(model, ZERO, ZERO, thrust, ZERO)
    assert slopes == pytest.approx((s["aileron_mx"], s["elevator_my"], s["rudder_mz"]), rel=1e-6)
    assert force[2] == pytest.approx(s["elevator_fz"], rel=1e-6)


def test_zero_airspeed_ratios_to_the_papers_hover_model(pogo: VehicleParams, model: SegmentModel) -> None:
    """The two models no longer agree at zero airspeed, by design: the paper's strips (Eqs.
    7, 13-14, 16, 19) are thin-airfoil theory in an unbounded stream over the whole chord, 6 to
    9 times the force the jet can give; the full model's surfaces act where they are. The
    ratios (full / paper) of the control derivatives, which the README reports, follow from
    the closed forms of the two tests above and Sec. II; each channel keeps its sign."""
    thrust = pogo.weight_n
    full = control_moments(model, ZERO, ZERO, thrust, ZERO)[1]
    paper = control_effectiveness(pogo, thrust)
    ratios = [f / p for f, p in zip(full, paper, strict=True)]
    assert all(r > 0.0 for r in ratios)  # same signs: the gains' sign checks hold for both
    assert ratios == pytest.approx([0.1125, 0.4558, 0.4126], abs=5e-4)


def test_sinking_tail_first_costs_the_aileron_first(pogo: VehicleParams, model: SegmentModel) -> None:
    """Sinking nose up, the outer elevons (outside the jet) meet the air from their trailing
    edge, and their aileron moment opposes the jet's: the aileron fades and changes sign, the
    elevator and rudder (in the jet) barely change. The limit the 6-DOF policy sinks at is
    where the aileron keeps half its power: there, to the bisection's 1 mm/s, half; both other
    channels above 0.8; with less thrust (a weaker jet against the same air) it comes sooner.
    """
    thrust = pogo.weight_n
    limit = tail_first_sink_limit(model, thrust, 0.5)
    rest = control_moments(model, ZERO, ZERO, thrust, ZERO)[1]

    def ratios(speed: float, t: float = thrust) -> list[float]:
        slopes = control_moments(model, (-speed, 0.0, 0.0), ZERO, t, ZERO)[1]
        at_rest = control_moments(model, ZERO, ZERO, t, ZERO)[1]
        return [b / r for b, r in zip(slopes, at_rest, strict=True)]

    assert ratios(limit)[0] > 0.5 > ratios(limit + 1e-3)[0]
    assert min(ratios(limit)[1:]) > 0.8
    assert all(b < 0.0 for b in rest[:2])
    # The aileron's sign changes between 1 and 1.3 m/s at the weight (descending at the sum of
    # the path's 0.4 m/s and the 1 m/s hover closing speed would reverse it).
    assert ratios(1.0)[0] > 0.0 > ratios(1.3)[0]
    assert tail_first_sink_limit(model, 0.9 * thrust, 0.5) < limit
    assert tail_first_sink_limit(model, thrust, 0.25) > limit
    with pytest.raises(ValueError, match="fraction"):
        tail_first_sink_limit(model, thrust, 1.0)


def test_undeflected_surfaces_add_nothing(pogo: VehicleParams, model: SegmentModel) -> None:
    """With no deflection the wrench is that of the same strips without control surfaces, in
    any state (the surfaces' loads are all proportional to their deflection)."""
    bare = dataclasses.replace(
        model, segments=tuple(dataclasses.replace(s, surface=NO_SURFACE) for s in model.segments)
    )
    rng = np.random.default_rng(7)
    for _ in range(200):
        v, w, wind = rng.uniform(-12.0, 12.0, 3), rng.uniform(-3.0, 3.0, 3), rng.uniform(-3.0, 3.0, 3)
        thrust = float(rng.uniform(0.0, pogo.max_thrust_n))
        args = (tuple(v), tuple(w), tuple(wind), thrust, ZERO)
        assert segment_wrench(model, *args) == segment_wrench(bare, *args)


def test_loads_are_affine_in_each_deflection(pogo: VehicleParams, model: SegmentModel) -> None:
    """What the trim solvers rely on: half a deflection gives half the change, in any state."""
    rng = np.random.default_rng(3)
    for _ in range(100):
        v, w = tuple(rng.uniform(-12.0, 12.0, 3)), tuple(rng.uniform(-3.0, 3.0, 3))
        thrust = float(rng.uniform(0.0, pogo.max_thrust_n))
        d = rng.uniform(-0.4, 0.4, 3)
        base = np.array(segment_wrench(model, v, w, ZERO, thrust, ZERO))
        full = np.array(segment_wrench(model, v, w, ZERO, thrust, tuple(d)))
        half = np.array(segment_wrench(model, v, w, ZERO, thrust, tuple(d / 2)))
        np.testing.assert_allclose(half - base, (full - base) / 2, rtol=1e-9, atol=1e-12)


def test_loads_are_continuous_in_airspeed(pogo: VehicleParams, model: SegmentModel) -> None:
    """From hover to 15 m/s, along the nose (a tip-over), belly first (a hover translation) and
    obliquely,
    with thrust, rates and deflections held: no jump anywhere, where the jet's share fades or a
    strip's bound takes over. Sampled every 5 mm/s, the largest step is then sampled ten times
    finer: a continuous load's step shrinks with it (to a tenth where it is smooth), a jump's
    stays whole."""
    speeds = np.linspace(0.0, 15.0, 3001)
    for direction in ((math.cos(0.3), 0.0, math.sin(0.3)), (0.0, 0.0, 1.0), (0.0, 0.6, 0.8)):
        for deflections in (ZERO, (0.2, -0.1, 0.15)):

            def loads(
                speed: float,
                d: tuple[float, float, float] = direction,
                surfaces: tuple[float, float, float] = deflections,
            ) -> np.ndarray:
                v = (speed * d[0], speed * d[1], speed * d[2])
                return np.array(segment_wrench(model, v, (0.1, -0.2, 0.1), ZERO, 3.0, surfaces))

            samples = np.array([loads(s) for s in speeds])
            steps = np.abs(np.diff(samples, axis=0)).max(axis=1)
            i = int(np.argmax(steps))
            fine = np.array([loads(s) for s in np.linspace(speeds[i], speeds[i + 1], 11)])
            assert np.abs(np.diff(fine, axis=0)).max() < 0.5 * steps[i]
            # And no step steeper than the fastest smooth growth, the whole planform broadside
            # at 15 m/s: d(1/2 rho V^2 S CN) / dV = rho V S CN with CN <= 2 (N per m/s).
            area = pogo.wing.area_m2 + pogo.tail.area_m2
            assert steps.max() < pogo.environment.air_density_kg_m3 * 15.0 * area * 2.0 * 0.005


# --- the swirl -------------------------------------------------------------------------


def test_the_swirl_returns_the_propeller_torque(pogo: VehicleParams, model: SegmentModel) -> None:
    """Hovering, the jet leaves the propeller with the torque's angular momentum (Eq. 2's Mp;
    the MuJoCo motor applies -Mp to the airframe). The wing and fin strips in the jet are a
    stator: each slab's swirl is turned to its strip's plane by a pressure force that the jet's
    momentum bounds, and the swirl rate is set so that the slabs, fully straightened, return
    exactly Mp (all of them are: the jet is thinner than their chords). What the skin friction
    along the swirling flow adds is CD(0) tan(phi) / (2 pi k) of it: under 2% here (phi ~ 14 deg
    at most, k >= 0.06, CD(0) = 0.0079). The rolling moment opposes the propeller's reaction."""
    thrust = pogo.weight_n
    rho = pogo.environment.air_density_kg_m3
    omega = pogo.propeller.max_speed_rad_s * math.sqrt(thrust / pogo.max_thrust_n)
    mp = propeller_torque(pogo.propeller.torque_coefficient, rho, omega, pogo.propeller.diameter_m)
    mx = segment_wrench(model, ZERO, ZERO, ZERO, thrust, ZERO)[3]
    assert mp <= mx <= 1.02 * mp
    # Spinning the other way, the swirl and its return flip with it.
    other = dataclasses.replace(model, spin_direction=-1)
    assert segment_wrench(other, ZERO, ZERO, ZERO, thrust, ZERO)[3] == pytest.approx(-mx, rel=1e-12)
    # The aileron trim against the propeller's reaction is then all but nothing (the paper's
    # model, with no swirl, needs 3 deg of its much stronger aileron).
    aileron = control_moments(model, ZERO, ZERO, thrust, ZERO)[1][0]
    assert abs((mx - mp) / aileron) < math.radians(1.0)


def test_slabs_of_the_jet(pogo: VehicleParams, model: SegmentModel) -> None:
    """The strips in the jet cover it: on each surface (both sides) their slabs add up to the
    jet's cross-section; their second moment, which sets the swirl, is the continuous jet's
    pi R^4 / 2 (half from the wing, half from the fins) to within the two-strip quadrature."""
    radius = _jet_radius(pogo)
    inside = [s for s in model.segments if s.in_slipstream]
    for prefix in ("wing", "fin"):
        area = sum(s.jet_thickness_m * s.span_m for s in inside if s.name.startswith(prefix))
        assert area == pytest.approx(math.pi * radius**2, rel=1e-12)
    assert model.slab_second_moment_m4 == pytest.approx(math.pi * radius**4 / 2, rel=0.08)


def test_mirror_symmetry(model: SegmentModel) -> None:
    """Mirroring in the x-z plane flips v, p, r, swaps the elevons, flips the rudder and turns
    the propeller (and its swirl) the other way: Fy, Mx and Mz change sign, the rest stays."""
    mirrored = dataclasses.replace(model, spin_direction=-model.spin_direction)
    w = segment_wrench(model, (6.0, 1.5, 2.0), (0.3, -0.2, 0.4), ZERO, 2.0, (0.05, -0.1, 0.07))
    m = segment_wrench(mirrored, (6.0, -1.5, 2.0), (-0.3, -0.2, -0.4), ZERO, 2.0, (-0.1, 0.05, -0.07))
    assert m == pytest.approx((w[0], -w[1], w[2], -w[3], w[4], -w[5]), rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_rotation_is_damped(model: SegmentModel, axis: int) -> None:
    """Rotating about any body axis, in hover or cruise, the segments oppose the rotation."""
    for velocity, thrust in ((ZERO, 3.4), ((10.0, 0.0, 0.8), 0.2)):
        rates = [0.0, 0.0, 0.0]
        base = segment_wrench(model, velocity, rates, ZERO, thrust, ZERO)
        rates[axis] = 1.0
        spun = segment_wrench(model, velocity, rates, ZERO, thrust, ZERO)
        assert spun[3 + axis] - base[3 + axis] < 0.0


def test_wind_is_relative_motion(model: SegmentModel) -> None:
    """Flying at v through still air and hovering in a wind of -v give the same loads."""
    a = segment_wrench(model, (7.0, 1.0, 2.0), (0.1, 0.2, 0.3), ZERO, 1.0, (0.01, 0.02, 0.03))
    b = segment_wrench(model, ZERO, (0.1, 0.2, 0.3), (-7.0, -1.0, -2.0), 1.0, (0.01, 0.02, 0.03))
    assert a == pytest.approx(b, rel=1e-12, abs=1e-14)


def test_falling_flat_is_a_flat_plate(pogo: VehicleParams, model: SegmentModel) -> None:
    """Motor off, falling belly first at 5 m/s: every wing segment is at 90 deg, so the wing
    pushes back with 1/2 rho V^2 S_wing CD(90) (1.8 in the data, the flat plate's ~2) and
    forward with CL(90) = 0.07 (the data's); the fins, edge-on, add nothing."""
    rho = pogo.environment.air_density_kg_m3
    fx, fy, fz, mx, my, mz = segment_wrench(model, (0.0, 0.0, 5.0), ZERO, ZERO, 0.0, ZERO)
    q_s = 0.5 * rho * 25.0 * pogo.wing.area_m2
    assert fz == pytest.approx(-q_s * 1.8, rel=1e-9)
    assert fx == pytest.approx(q_s * 0.07, rel=1e-9)
    assert (fy, mx, mz) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    # The broadside plate's centre of pressure is at mid-chord, well behind the CM: nose down.
    assert my < 0.0


def test_level_flight_trim(pogo: VehicleParams, model: SegmentModel) -> None:
    """At 10 m/s: lift = weight (less the thrust's share, T sin alpha), drag = thrust (less its
    weight component), no pitching moment, with a small alpha and up-elevon trim (the Pogo is
    nose heavy). Level flight needs a fraction of the hover thrust."""
    trim = trim_level_flight(pogo, model, 10.0)
    w = pogo.weight_n
    assert trim.lift_n + trim.thrust_n * math.sin(trim.alpha_rad) == pytest.approx(w, rel=1e-9)
    assert trim.drag_n == pytest.approx(trim.thrust_n * math.cos(trim.alpha_rad), rel=1e-9)
    velocity = (10.0 * math.cos(trim.alpha_rad), 0.0, 10.0 * math.sin(trim.alpha_rad))
    de = trim.delta_e_rad
    my = segment_wrench(model, velocity, ZERO, ZERO, trim.thrust_n, (de, de, 0.0))[4]
    assert my == pytest.approx(0.0, abs=1e-9)
    assert 0.0 < trim.alpha_rad < math.radians(10.0)
    assert trim.delta_e_rad < 0.0
    assert trim.thrust_n < 0.1 * w
    # Faster: less alpha; the thin-airfoil estimate alpha ~ W / (q S 2 pi) bounds it below
    # (the up-elevon costs lift, so the trimmed wing flies at more than that).
    fast = trim_level_flight(pogo, model, 14.0)
    assert fast.alpha_rad < trim.alpha_rad
    for t in (trim, fast):
        q = 0.5 * pogo.environment.air_density_kg_m3 * t.speed_m_s**2
        assert t.alpha_rad > w / (q * pogo.wing.area_m2 * 2 * math.pi)


def test_segments_tile_the_planforms(pogo: VehicleParams, model: SegmentModel) -> None:
    wing = sum(s.area_m2 for s in model.segments if s.name.startswith("wing"))
    fins = sum(s.area_m2 for s in model.segments if s.name.startswith("fin"))
    assert wing == pytest.approx(pogo.wing.area_m2, rel=1e-12)
    assert fins == pytest.approx(pogo.tail.area_m2, rel=1e-12)
    inside = [s for s in model.segments if s.in_slipstream]
    ds = pogo.propeller.diameter_m / math.sqrt(2)
    assert all(abs(s.point[1]) < ds / 2 and abs(s.point[2]) < ds / 2 for s in inside)
    assert np.isclose(
        sum(s.area_m2 for s in inside if s.name.startswith("wing")),
        2 * _trapezoid_area(pogo.wing.root_chord_m, pogo.wing.tip_chord_m, pogo.wing.semispan_m, 0, ds / 2),
    )
