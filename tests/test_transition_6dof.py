"""The 6-DOF Fig. 7 flight (issue #4): MuJoCo, full-envelope aerodynamics, the paper's path.

:func:`~tailsitter.paths.figure7_path`, the path the point-mass reproduction
(test_longitudinal.py) flies within +-0.1 m, flown from standing on the ground
(``InitialState()``) to standing on the ground again by
:func:`~tailsitter.control.trajectory_policy.figure7_controller`: Eqs. 43-46 solved with the plant's
own trimmed strip loads, commanding the quaternion attitude loop (Eqs. 25-27), with
``aero="full"`` and the Sheldahl & Klimas NACA 0012 sections at Re 3.6e5.

One 350 s run of the built-in scenario ``fig7_transition_6dof`` (about 50 s of wall time,
outputs included) shared by the module's tests. Errors are taken against the path itself
(``x_cmd_m``, ``z_cmd_m``, what the summary and the figure report), not the controller's
reference (``x_ref_m``, ``z_ref_m``), which after the pull-up holds where the manoeuvre ended
and then rejoins the path.

Measured on this flight, per segment of ``segment_spans()``, error max / RMS, m::

    segment           span, s        x               z
    hover (ground)      0 -   5     0     / 0       0     / 0
    climb               5 -  87     0     / 0       0.005 / 0.001
    transition         87 - 103    34.3   / 24.7    0.61  / 0.22
    level             103 - 163    31.4   / 13.1    0.05  / 0.012
    pull_up           163 - 167     0.006 / 0.003   0.28  / 0.18
    transition_back   167 - 177     6.5   / 3.9    16.6   / 9.3
    hover             177 - 186     5.3   / 5.2    14.8   / 14.0
    descent           186 - 326.5   5.3   / 2.7    14.0   / 7.3
    hover (landing)   326.5 - 350   0.14  / 0.06    0.04  / 0.004

Why it cannot match the point mass in the transitions: between ~3 and ~7.5 m/s this Pogo has
no trimmed level flight (:class:`~tailsitter.control.trajectory_policy.TransitionManeuvers`). It
tips over at full thrust in about a second once the path moves at 0.5 m/s, and stays above
9 m/s on the wing (trimmed stall at 7.6 m/s), so it runs ahead of the path's 16 s
acceleration and closes the lead at the 1 m/s the 10 m/s level path gains on it. At the other
end it zooms up out of the cruise into the vertical and rejoins the path over ``rejoin_s``.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from numpy.typing import NDArray
from rrd import assert_figure7_outputs

from tailsitter import VehicleParams
from tailsitter.aero.sections import section_curves
from tailsitter.aero.segments import SegmentModel
from tailsitter.control.trajectory import (
    TrajectoryGains,
    desired_quaternion,
    plane_loads,
    strip_command,
    trimmed_loads,
)
from tailsitter.control.trajectory_policy import (
    MODES,
    REST_SPEED_M_S,
    TrajectoryController,
    figure7_controller,
)
from tailsitter.params import with_overrides
from tailsitter.paths import (
    Climb,
    Hover,
    Level,
    LongitudinalPath,
    PathSample,
    PullUp,
    Transition,
    TransitionBack,
    figure7_path,
    rejoin,
)
from tailsitter.plant.simulator import GroundContact, Simulator
from tailsitter.runner import RunResult, SafetyMonitor, fly, run
from tailsitter.scenario import load_scenario
from tailsitter.state import InitialState, VehicleState

DURATION_S = 350.0  # Fig. 7's time axis
DEG = math.pi / 180.0
# A "sudden" change happens within SUDDEN_S, as in test_longitudinal.py: 2.5 pitch time
# constants, 16-64 times shorter than the path's blends.
SUDDEN_S = 0.25
TELEMETRY = (
    "x_m",
    "x_cmd_m",
    "z_m",
    "z_cmd_m",
    "x_error_m",
    "z_error_m",
    "pitch_rad",
    "pitch_cmd_rad",
    "thrust_cmd_n",
)


@dataclasses.dataclass(frozen=True)
class Flight:
    """The run's recorded columns and outputs, the path sampled at the same ticks, the policy."""

    result: RunResult
    path: LongitudinalPath
    reference: dict[str, NDArray[np.float64]]  # path.sample_arrays at the log's times
    controller: TrajectoryController

    @property
    def columns(self) -> dict[str, NDArray[np.float64]]:
        return self.result.columns

    @property
    def time_s(self) -> NDArray[np.float64]:
        return self.columns["time_s"]

    @property
    def x_error_m(self) -> NDArray[np.float64]:
        return self.columns["x_m"] - self.reference["x_m"]

    @property
    def z_error_m(self) -> NDArray[np.float64]:
        return self.columns["z_m"] - self.reference["z_m"]

    @property
    def airspeed_m_s(self) -> NDArray[np.float64]:
        c = self.columns
        return np.hypot(c["v_north_m_s"], c["v_down_m_s"])  # still air, heading north

    @property
    def alpha_rad(self) -> NDArray[np.float64]:
        """The freestream angle of attack of the outer wing: pitch over the flight path."""
        c = self.columns
        return c["pitch_rad"] - np.arctan2(-c["v_down_m_s"], c["v_north_m_s"])

    def mode_is(self, name: str) -> NDArray[np.bool_]:
        return np.asarray(self.columns["mode"] == MODES.index(name))

    def between(self, t0: float, t1: float) -> NDArray[np.bool_]:
        return np.asarray((self.time_s >= t0) & (self.time_s < t1))


@pytest.fixture(scope="module")
def flight(pogo: VehicleParams, tmp_path_factory: pytest.TempPathFactory) -> Flight:
    """The built-in scenario, run as ``tailsitter run fig7_transition_6dof`` runs it."""
    result = run(load_scenario("fig7_transition_6dof"), tmp_path_factory.mktemp("fig7_6dof"))
    # The scenario's policy, gain for gain (test_scenario.py pins the two equal).
    controller = figure7_controller(pogo, section_curves("naca0012"))
    path = controller.path
    return Flight(result, path, path.sample_arrays(result.columns["time_s"]), controller)


@pytest.fixture(scope="module")
def aero(pogo: VehicleParams) -> SegmentModel:
    return SegmentModel.from_vehicle(pogo, section_curves("naca0012"))


def _span(flight: Flight, index: int) -> tuple[str, float, float]:
    return flight.path.segment_spans()[index]


def _errors(flight: Flight, index: int) -> tuple[float, float, float, float]:
    """(x max, x RMS, z max, z RMS) of the error against the path in one segment, m."""
    _, t0, t1 = _span(flight, index)
    inside = flight.between(t0, t1 + (1e-9 if t1 >= DURATION_S else 0.0))
    ex, ez = flight.x_error_m[inside], flight.z_error_m[inside]
    return (
        float(np.max(np.abs(ex))),
        float(np.sqrt(np.mean(ex**2))),
        float(np.max(np.abs(ez))),
        float(np.sqrt(np.mean(ez**2))),
    )


def _largest_fall(flight: Flight, t0: float, t1: float) -> tuple[float, float]:
    """(largest thrust fall between two samples of [t0, t1], the thrust where it starts), N."""
    thrust = flight.columns["thrust_n"][flight.between(t0, t1)]
    falls = thrust - np.minimum.accumulate(thrust[::-1])[::-1]
    i = int(np.argmax(falls))
    return float(falls[i]), float(thrust[i])


def _drag_free_change(path: LongitudinalPath, mass: float, g: float, t0: float, t1: float) -> float:
    """How much m |a_d - G/m| varies over [t0, t1]: what the path alone asks of the thrust."""
    s = path.sample_arrays(np.linspace(t0, t1, 201))
    need = mass * np.hypot(s["x_ddot_m_s2"], s["z_ddot_m_s2"] + g)
    return float(need.max() - need.min())


def _first(flight: Flight, name: str, after_s: float = 0.0) -> float:
    """The first time the controller is in mode ``name`` after ``after_s``, s."""
    t = flight.time_s
    return float(t[flight.mode_is(name) & (t > after_s)][0])


def _level_trim(pogo: VehicleParams, aero: SegmentModel, speed: float) -> tuple[float, float]:
    """(pitch, thrust) of steady level flight at ``speed`` in the plant's trimmed strip model."""
    g = pogo.environment.gravity_m_s2
    here = PathSample(0.0, (0.0, 0.0), (speed, 0.0), (0.0, 0.0), (0.0, 0.0))
    pitch, thrust = 0.1, 0.2
    for _ in range(20):  # the slipstream of the thrust guess: a fixed point within a few passes
        c = strip_command(
            aero,
            pogo.mass.mass_kg,
            g,
            TrajectoryGains(1.0, 1.0),
            (0.0, 0.0),
            (speed, 0.0),
            here,
            pitch,
            thrust,
            elevator_limit_rad=pogo.elevons.deflection_limit_rad,
        )
        pitch, thrust = c.pitch_command_rad, c.thrust_n
    return pitch, thrust


# --- the flight -------------------------------------------------------------------------


def test_flies_the_whole_path_and_lands_standing(flight: Flight, pogo: VehicleParams) -> None:
    t = flight.time_s
    # "ok": the safety monitor saw no hull or propeller contact, no hard touchdown, no divergence.
    assert flight.result.status == "ok", flight.result.message
    assert t[-1] == pytest.approx(DURATION_S, abs=1e-6)
    assert np.all(np.isfinite(flight.columns["thrust_n"]))
    assert set(TELEMETRY) <= set(flight.columns)
    # The regimes in the order the path asks for them, each entered once: no fallback, no stall-out.
    modes = flight.columns["mode"].astype(int)
    sequence = [MODES[m] for i, m in enumerate(modes) if i == 0 or m != modes[i - 1]]
    assert sequence == ["landed", "vertical", "tip_over", "wing", "pull_up", "vertical", "landed"]
    # Standing on its feet at the path's end (at rest, nose up, at the standing height), motor off.
    speed = np.linalg.norm([flight.columns[f"v_{a}_m_s"][-1] for a in ("north", "east", "down")])
    assert speed < 1e-3  # still: the surfaces held neutral (moving, their servos rock it at 3 mm/s)
    end_x, end_z = flight.reference["x_m"][-1], flight.reference["z_m"][-1]
    # 0.2 m: the feet touch with the hover loop (0.8 rad/s) still closing the 0.1 m the
    # descent's 4 s deceleration leaves; standing, the vehicle stays where it touched.
    assert abs(flight.columns["x_m"][-1] - end_x) < 0.2
    assert abs(flight.columns["z_m"][-1] - end_z) < 0.01  # on the ground: contact penetration
    assert flight.columns["pitch_rad"][-1] == pytest.approx(math.pi / 2, abs=1 * DEG)  # on its tail
    assert flight.columns["thrust_cmd_n"][-1] == 0.0
    # No lateral departure: the cross-track hold (0.8 rad/s, an addition: the paper's generator
    # is longitudinal) keeps within 3 spans of 0.65 m through the regime changes; a roll-off
    # in a handover leaves the path plane by tens of metres.
    assert abs(flight.columns["cross_track_m"]).max() < 3 * 0.65


def test_climb_and_landing_track_within_the_papers_band(flight: Flight) -> None:
    """Nose up at 0.4 m/s the wing is edge-on to the flow and the 6-DOF flies like the paper's
    point mass: Fig. 7's +-0.1 m band holds, on x and z, max and RMS."""
    x_max, x_rms, z_max, z_rms = _errors(flight, 0)
    assert max(x_max, x_rms, z_max, z_rms) < 1e-3  # standing on the ground, motor off
    x_max, x_rms, z_max, z_rms = _errors(flight, 1)
    assert x_max <= 0.1
    assert z_max <= 0.1
    assert x_rms <= 0.05
    assert z_rms <= 0.05
    x_max, x_rms, z_max, z_rms = _errors(flight, 8)
    # x: 0.2 m, the touchdown drift above; z: the paper's band (touchdown on the feet).
    assert x_max <= 0.2
    assert x_rms <= 0.1
    assert z_max <= 0.1
    assert z_rms <= 0.05


def test_transition_and_level_lead_is_the_speed_floors(flight: Flight) -> None:
    """The only large error of the forward flight is the lead the wing's speed floor forces.

    Tipping over when the path moves at ``tip_over_start_speed`` and flying no slower than
    ``speed_floor`` (the trimmed stall is 7.6 m/s), the vehicle can get ahead of the path by at
    most ``e_b(t)``, the integral of ``v_cap - v_path`` since the tip-over started, never
    negative (``v_cap`` = the floor plus 0.2 m/s for the floor's first-order overshoot). In
    level flight the path outruns the floor and e_b falls back to zero: from then on, the
    wing-borne band. Checked pointwise, so the RMS follows.
    """
    ts = flight.controller.transitions
    t = flight.time_s
    (_, t_start, _), (_, _, t_end) = _span(flight, 2), _span(flight, 3)
    ref = flight.reference
    v_path = np.hypot(ref["x_dot_m_s"], ref["z_dot_m_s"])
    t0 = float(t[(t > t_start - 5.0) & (v_path > ts.tip_over_start_speed_m_s)][0])
    v_cap = ts.speed_floor_m_s + 0.2
    inside = flight.between(t0, t_end)
    bound = np.zeros(int(inside.sum()))
    dt = np.diff(t[inside], prepend=t0)
    for i, (step, v) in enumerate(zip(dt, v_path[inside], strict=True)):
        bound[i] = max((bound[i - 1] if i else 0.0) + (v_cap - v) * step, 0.0)
    ex = flight.x_error_m[inside]
    # 0.5 m: the lead band: the hover loop's error at the tip-over start plus the wing-borne band.
    assert np.all(ex <= bound + 0.5)
    assert float(ex.min()) >= -1.0  # never behind: a stall-out would lag the path
    # The bound is gone before the level flight ends (the path's 10 m/s outruns the floor),
    # and from then on the wing-borne loop (a double pole at sqrt(kp) = 1.2 rad/s) closes the
    # 0.5 m left to the paper's band in ~2.5 s, (1 + w t) exp(-w t) = 0.2: allow 5 s.
    assert bound[-1] == 0.0
    peak = int(np.argmax(bound))
    t_zero = float(t[inside][peak:][bound[peak:] == 0.0][0])
    caught = flight.between(t_zero + 5.0, t_end)
    assert float(np.max(np.abs(flight.x_error_m[caught]))) < 0.1


def test_wing_borne_height_band(flight: Flight, pogo: VehicleParams, aero: SegmentModel) -> None:
    """Wing-borne, the height error is the lift the attitude loop's pitch lag costs.

    Eq. 42 has no integral: the height settles where ``m kp e`` makes up the lift lost to the
    pitch lagging its command by ``d``, ``e = (dL/dtheta) d / (m kp)``, dL/dtheta the trimmed
    strip model's lift slope at the 10 m/s cruise (~49 N/rad). Allow a lag of 0.3 deg in the
    level and the pull-up segments (asserted: the elevator's integral removes the servos'
    sag, the one standing cause): 0.5 m.
    """
    lag = 0.3 * DEG
    pitch, thrust = _level_trim(pogo, aero, 10.0)

    def vertical(theta: float) -> float:
        fx, fz, _, _ = trimmed_loads(aero, theta, 10.0, 0.0, thrust, pogo.elevons.deflection_limit_rad)
        return fx * math.sin(theta) - fz * math.cos(theta) + thrust * math.sin(theta)

    slope = (vertical(pitch + 0.01) - vertical(pitch - 0.01)) / 0.02
    kp = flight.controller.gains.kp_per_s2
    band = slope * lag / (pogo.mass.mass_kg * kp)
    assert 0.3 < band < 0.6  # the formula's value here: 0.5 m
    for index in (3, 4):  # level, pull_up
        _, t0, t1 = _span(flight, index)
        inside = flight.between(t0, t1)
        c = flight.columns
        assert float(np.max(np.abs(c["pitch_rad"][inside] - c["pitch_cmd_rad"][inside]))) <= lag
        _, _, z_max, z_rms = _errors(flight, index)
        assert z_max <= band
        assert z_rms <= band / 2
    # The transition: the tip-over holds the height on thrust alone, then hands it to the wing.
    # 1 m: weight on neither (a stall-out in the handover) drops the vehicle 1 m in 0.45 s.
    _, _, z_max, z_rms = _errors(flight, 2)
    assert z_max <= 1.0
    assert z_rms <= 0.5


def test_zoom_and_rejoin(flight: Flight) -> None:
    """Out of the cruise the vehicle pulls up into the vertical, not along the path.

    The pull-up (alpha at its limit, the pitch rising at most at ``pull_up_rate_rad_s``, the
    thrust holding the entry speed to ``pull_up_keep_deg`` of climb, then bleeding it) climbs
    higher than the path's own pull-up and slide, and ends past the path's stopping point:
    the vehicle hovers where it ended, then rejoins the path over ``rejoin_s``. So, after the
    pull-up, the error against the path is the hover loop's error to its own reference (1 m
    at most: its overshoot of the hold point after the 3 m/s vertical exit, 0.5 m measured)
    plus the reference's offset from the path, which :func:`rejoin`'s quintic fades out from
    the moment the path comes to rest. Both are checked pointwise. The offset itself is the
    zoom's size (reported in the module docstring); here only its signs, which a zoom must
    have: above the path and past its stop (a stall-out would be below and short).
    """
    c, t = flight.columns, flight.time_s
    ts = flight.controller.transitions
    ref = flight.reference
    hold_start = _first(flight, "vertical", after_s=100.0)
    descent_end = _span(flight, 8)[1]
    # Above the path, never below it, from the pull-up on.
    after = flight.between(_span(flight, 4)[1], descent_end)
    assert float(flight.z_error_m[after].min()) >= -1.0
    # The hover loop tracks its reference (hold, then rejoin) within 1 m.
    hover = flight.between(hold_start + 5.0, descent_end)
    assert float(np.max(np.abs(c["x_m"][hover] - c["x_ref_m"][hover]))) <= 1.0
    assert float(np.max(np.abs(c["z_m"][hover] - c["z_ref_m"][hover]))) <= 1.0
    # The rejoin starts at the first held tick with the path at rest.
    held = t >= hold_start
    start = int(np.flatnonzero(held & (np.abs(ref["x_dot_m_s"]) <= REST_SPEED_M_S))[0])
    offset_x = c["x_ref_m"][start] - ref["x_m"][start]
    offset_z = c["z_ref_m"][start] - ref["z_m"][start]
    assert offset_x > 0.0
    assert offset_z > 0.0
    u = np.clip((t - t[start]) / ts.rejoin_s, 0.0, 1.0)
    fade = 1.0 - u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
    rejoining = flight.between(t[start], descent_end)
    np.testing.assert_allclose(c["x_ref_m"][rejoining], (ref["x_m"] + offset_x * fade)[rejoining], atol=1e-9)
    np.testing.assert_allclose(c["z_ref_m"][rejoining], (ref["z_m"] + offset_z * fade)[rejoining], atol=1e-9)
    tracked = rejoining & hover
    assert np.all(np.abs(flight.x_error_m[tracked]) <= offset_x * fade[tracked] + 1.0)
    assert np.all(np.abs(flight.z_error_m[tracked]) <= offset_z * fade[tracked] + 1.0)
    # Rejoined: from rest + rejoin_s on, the reference is the path and the band is the hover's.
    rejoined = flight.between(t[start] + ts.rejoin_s, descent_end)
    assert rejoined.sum() > 1000  # 10 s at least: the descent is long enough to rejoin
    assert float(np.max(np.abs(flight.x_error_m[rejoined]))) <= 0.2  # 0.2 m: as at touchdown
    assert float(np.max(np.abs(flight.z_error_m[rejoined]))) <= 0.1  # the paper's band


def test_no_stall_out(flight: Flight) -> None:
    """Stall-out, quantified: the wing never stalls wing-borne and the attitude never departs.

    Wing-borne the outer wing sees the freestream at ``pitch - gamma`` (no slipstream, no
    rotation to speak of): it stays below the section's lift peak (10 deg at Re 3.6e5) and
    the airspeed above the floor, 1.3 m/s above the trimmed stall. The pitch follows its
    command everywhere (the departure of the old controller, the tuck-under at 92 s, left it
    by 60 deg within a second, pitching at 4-6 rad/s).
    """
    c, t = flight.columns, flight.time_s
    ts = flight.controller.transitions
    section = section_curves("naca0012")
    grid = np.linspace(0.0, 20.0 * DEG, 2001)
    lift_peak = float(grid[np.argmax(section.cl_array(grid))])
    wing = flight.mode_is("wing")
    assert float(flight.alpha_rad[wing].max()) < lift_peak
    assert float(flight.alpha_rad[wing].min()) > -ts.alpha_limit_rad  # never pushed over
    # 0.1 m/s: the floor is first order at kd = 2.4 /s, the handover dips it by that much.
    assert float(flight.airspeed_m_s[wing].min()) >= ts.speed_floor_m_s - 0.1
    error = np.abs(c["pitch_rad"] - c["pitch_cmd_rad"])
    # 8 deg: the tip-over's 1.25 rad/s ramp start against the 10 rad/s loop, rate / w = 7.2 deg.
    assert float(error.max()) <= 8.0 * DEG
    # 2.5 deg wing-borne: the tip-over's pitch-rate transient decaying at the handover.
    assert float(error[wing].max()) <= 2.5 * DEG
    assert float(c["pitch_rad"].min()) >= ts.wing_pitch_floor_rad  # no dive
    # Twice the fastest commanded pitch rate (1.5 rad/s): no runaway rotation about any axis.
    for axis in ("p", "q", "r"):
        assert float(np.max(np.abs(c[f"{axis}_body_rad_s"]))) <= 3.0
    # The speed band with no trim is crossed fast: the ramp's length plus 1 s to gain speed.
    tip = t[flight.mode_is("tip_over")]
    assert tip[-1] - tip[0] <= (math.pi / 2 - ts.tip_over_pitch_rad) / ts.tip_over_rate_rad_s + 1.0


def test_thrust_vertical_against_level(flight: Flight, pogo: VehicleParams, aero: SegmentModel) -> None:
    """Fig. 7: "much more thrust is required for the vertical flight regions".

    Climbing at 0.4 m/s nose up, the thrust is the weight plus the slipstream's drag on the wing
    and fins (the strip model at zero airspeed: at most the skin friction of the strips in the
    jet, 1/2 rho Vs^2 CD(0) on their area, less the little suction the swirl gives them); in the
    caught-up cruise it is the trimmed level thrust of the same model at 10 m/s.
    """
    c = flight.columns
    weight = pogo.weight_n
    slipstream_drag = -plane_loads(aero, math.pi / 2, 0.0, 0.0, weight, 0.0)[0]
    rho = pogo.environment.air_density_kg_m3
    immersed = sum(s.area_m2 for s in aero.segments if s.in_slipstream)
    friction = 0.5 * rho * (2 * weight / (rho * pogo.propeller.disc_area_m2)) * 0.0079 * immersed
    assert 0.0 < slipstream_drag < friction
    climb = flight.between(10.0, 85.0)  # after the take-off blend, before the tip-over
    # 0.5%: the 0.4 m/s freestream's drag and the slipstream growing with the thrust.
    assert float(np.mean(c["thrust_n"][climb])) == pytest.approx(weight + slipstream_drag, rel=0.005)
    _, level_thrust = _level_trim(pogo, aero, 10.0)
    cruise = flight.between(_span(flight, 3)[2] - 20.0, _span(flight, 3)[2])  # level, caught up
    # 2%: the lateral hold's bank and the elevator's integral move the trim by a hair.
    assert float(np.mean(c["thrust_n"][cruise])) == pytest.approx(level_thrust, rel=0.02)
    # The point mass needs 28 times more; the 6-DOF's wing has the elevator's and fins' drag.
    assert float(c["thrust_n"][climb].min()) > 10 * float(c["thrust_n"][cruise].max())


def test_sudden_thrust_drops(flight: Flight, pogo: VehicleParams) -> None:
    """Fig. 8's two sudden drops appear, at regime changes rather than at the stall.

    Vertical to level: the tip-over runs at full thrust (the height held by the tilting
    propeller) until the wing flies at 9 m/s; there the wing takes the weight and the thrust
    falls to what the excess speed allows (none): more than half of it within SUDDEN_S of the
    handover, ten times what the path explains (the paper's mechanism, the lift re-attaching,
    is here the handover's). Level to vertical: the zoom's thrust, bleeding the speed in the
    vertical, drops when the hover takes over at the end of the slide into the vertical: more
    than 1% of the weight, the smallest step legible at Fig. 8's scale.
    """
    g = pogo.environment.gravity_m_s2
    mass = pogo.mass.mass_kg
    handover = _first(flight, "wing")
    fall, before = _largest_fall(flight, handover - SUDDEN_S, handover + SUDDEN_S)
    assert before == pytest.approx(pogo.max_thrust_n, rel=0.01)  # the tip-over's full thrust
    assert fall >= 0.5 * before
    path = flight.path
    assert fall >= 10 * _drag_free_change(path, mass, g, handover - SUDDEN_S, handover + SUDDEN_S)
    end_of_slide = _first(flight, "vertical", after_s=handover)
    fall, _ = _largest_fall(flight, end_of_slide - SUDDEN_S, end_of_slide + SUDDEN_S)
    assert fall >= 0.01 * pogo.weight_n
    assert fall >= 10 * _drag_free_change(path, mass, g, end_of_slide - SUDDEN_S, end_of_slide + SUDDEN_S)


def test_the_run_leaves_the_data_of_every_panel_of_figs_7_and_8(flight: Flight) -> None:
    """Pitch, thrust, x, z and their errors (Fig. 7 a-f; Fig. 8 is the thrust's detail) in
    the recording, the CSV and the figures; the summary agrees with the recording."""
    out = flight.result.out_dir
    assert out is not None
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok"
    assert len(summary["tracking"]["segments"]) == len(flight.path.segment_spans())
    assert_figure7_outputs(out, summary["tracking"])
    with (out / "timeseries.csv").open() as f:
        header = f.readline().strip().split(",")
    assert set(TELEMETRY) | {"thrust_n", "time_s"} <= set(header)
    # The summary's errors are the path's: the zoom's 16.6 m above it, not the hold's 0.7 m.
    assert summary["tracking"]["z_error_m"]["max"] == pytest.approx(
        float(np.max(np.abs(flight.z_error_m))), rel=1e-9
    )


# --- the pure pieces --------------------------------------------------------------------


def test_trimmed_loads_zero_the_moment_exactly(pogo: VehicleParams, aero: SegmentModel) -> None:
    """The loads are affine in the deflection: two evaluations trim exactly, at any alpha.

    Where the trim needs more than the throw, the deflection stops at the limit and the moment
    left over is the loads' own there: 40 deg nose up at 5 m/s on little thrust, the stalled
    wing's nose-down moment outgrows the full nose-up elevator (the untrimmable band of
    :class:`~tailsitter.control.trajectory_policy.TransitionManeuvers`).
    """
    limit = pogo.elevons.deflection_limit_rad
    for theta, x_dot, z_dot, thrust in ((0.07, 10.0, 0.0, 0.2), (0.6, 5.0, 0.5, 3.0), (1.4, 1.0, 0.2, 3.4)):
        fx, fz, de, my = trimmed_loads(aero, theta, x_dot, z_dot, thrust, limit)
        assert abs(de) < limit
        assert my == pytest.approx(0.0, abs=1e-12)
        assert plane_loads(aero, theta, x_dot, z_dot, thrust, de) == pytest.approx((fx, fz, 0.0), abs=1e-12)
    fx, fz, de, my = trimmed_loads(aero, 0.7, 5.0, 0.0, 0.5, limit)
    assert de == -limit  # full nose-up elevator (trailing edges up)
    assert my < 0.0  # and still nose down
    assert plane_loads(aero, 0.7, 5.0, 0.0, 0.5, -limit) == pytest.approx((fx, fz, my), abs=1e-12)


def test_strip_command_at_rest_is_the_hover(pogo: VehicleParams, aero: SegmentModel) -> None:
    """Still, with no error: nose up, the thrust the weight plus the slipstream's drag."""
    here = PathSample(0.0, (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0))
    weight = pogo.weight_n
    c = strip_command(
        aero,
        pogo.mass.mass_kg,
        pogo.environment.gravity_m_s2,
        TrajectoryGains(1.0, 1.0),
        (0.0, 0.0),
        (0.0, 0.0),
        here,
        math.pi / 2,
        weight,
        elevator_limit_rad=pogo.elevons.deflection_limit_rad,
    )
    assert c.consistent
    assert c.pitch_command_rad == pytest.approx(math.pi / 2, abs=1e-12)
    drag = -plane_loads(aero, math.pi / 2, 0.0, 0.0, weight, 0.0)[0]
    assert c.thrust_n == pytest.approx(weight + drag, rel=1e-9)


def test_rejoin_fades_the_offset_smoothly() -> None:
    path = figure7_path()
    offset, start, duration = (5.0, 14.0), 180.0, 120.0
    at_start = rejoin(path.sample(start), offset, start, duration)
    s0 = path.sample(start)
    assert at_start.position_m == pytest.approx((s0.position_m[0] + 5.0, s0.position_m[1] + 14.0), abs=1e-12)
    assert at_start.velocity_m_s == pytest.approx(s0.velocity_m_s, abs=1e-12)  # no step in rate
    assert rejoin(path.sample(start + duration), offset, start, duration) == path.sample(start + duration)
    mid = rejoin(path.sample(start + duration / 2), offset, start, duration)
    sm = path.sample(start + duration / 2)
    peak = 15.0 / 8.0 / duration  # the quintic's peak rate, at the middle
    assert mid.velocity_m_s[1] - sm.velocity_m_s[1] == pytest.approx(-14.0 * peak, rel=1e-12)
    # The peak fade rate, 0.22 m/s, stays below the 0.8 m/s descent where hovering turns unstable.
    assert 14.0 * peak < 0.8


# --- model error: the plant 10% lighter than the policy's model ---------------------------


@pytest.fixture(scope="module")
def light_flight(pogo: VehicleParams) -> tuple[dict[str, NDArray[np.float64]], GroundContact]:
    """The tested policy, designed on the nominal Pogo, flying a plant 10% lighter."""
    light = with_overrides(pogo, {"mass.mass_kg": 0.9 * pogo.mass.mass_kg}, "test")
    section = section_curves("naca0012")
    sim = Simulator(light, aero="full", section=section, initial=InitialState())
    log = fly(sim, figure7_controller(pogo, section), DURATION_S, monitor=SafetyMonitor(sim))
    columns = {name: log[name].copy() for name in log.names}
    return columns, sim.ground_contact()


def test_a_lighter_plant_still_climbs_on_the_path_and_lands(
    light_flight: tuple[dict[str, NDArray[np.float64]], GroundContact], pogo: VehicleParams
) -> None:
    """The nose-up integral (``hover_gains.ki_per_s3``) removes a thrust-to-weight error.

    The generator asks for thrust on the model's mass, so with Eq. 42 alone the height
    settles where ``kp e`` makes up the weight the model has too much per unit model mass,
    ``e = 0.1 g / kp = 1.53 m`` above the path, and never reaches the ground (the landing
    waits for it). With ki = 0.1 /s^3 the error's slowest poles are
    -0.25 +- 0.17j rad/s: 30 s after the climb starts it has decayed by exp(-7.5), to the
    paper's +-0.1 m band, and the vehicle lands standing as the nominal one does.
    """
    c, contact = light_flight
    t = c["time_s"]
    path = figure7_path()
    ref = path.sample_arrays(t)
    assert t[-1] == pytest.approx(DURATION_S, abs=1e-6)  # no crash, no divergence
    modes = c["mode"].astype(int)
    sequence = [MODES[m] for i, m in enumerate(modes) if i == 0 or m != modes[i - 1]]
    assert sequence == ["landed", "vertical", "tip_over", "wing", "pull_up", "vertical", "landed"]
    _, climb_start, climb_end = path.segment_spans()[1]
    settled = (t >= climb_start + 30.0) & (t < climb_end)
    assert float(np.max(np.abs(c["z_m"][settled] - ref["z_m"][settled]))) <= 0.1
    # Standing at the end, as the nominal flight (same 0.2 m touchdown drift, 0.01 m contact).
    assert contact.feet
    assert not contact.hull
    assert abs(c["x_m"][-1] - ref["x_m"][-1]) < 0.2
    assert abs(c["z_m"][-1] - ref["z_m"][-1]) < 0.01
    assert c["pitch_rad"][-1] == pytest.approx(math.pi / 2, abs=1 * DEG)
    # What it made up for: settled in the steady climb, the thrust is the plant's weight plus
    # the same slipstream drag, so the integral's force is the weight the model has too much,
    # (m_model - m_plant) g, or 0.1 g per unit model mass. 2%: exp(-0.25 * 80 s) settled, and
    # the drag of the 0.4 m/s climb, which the generator models at the same thrust.
    at_top = int(np.searchsorted(t, climb_end - 1.0))
    g = pogo.environment.gravity_m_s2
    assert c["integral_accel_z_m_s2"][at_top] == pytest.approx(0.1 * g, rel=0.02)


def test_a_change_of_cruise_speed_is_not_the_stop(pogo: VehicleParams) -> None:
    """Slowing from 12 to 10 m/s is not the deceleration to rest that the pull-up aims at.

    The regime logic alone, fed the path's own states (perfect tracking; 10 Hz ticks, the
    logic does not depend on the rate): the stopping point looked for at the first slowing
    (none within 120 s of cruise at 10 m/s) must be dropped when the slowing ends, so that
    the pull-up starts ``pull_up_distance_m`` before the real stop (within one tick's 1 m).
    """
    path = LongitudinalPath(
        (
            Hover(duration_s=1.0),
            Climb(rate_m_s=0.4, height_m=4.0, ramp_s=2.0),
            Transition(speed_m_s=12.0, duration_s=16.0),
            Level(speed_m_s=12.0, distance_m=200.0),
            Level(speed_m_s=10.0, distance_m=1500.0, ramp_s=4.0),  # 150 s: the stop is far
            PullUp(climb_rate_m_s=1.5, duration_s=4.0),
            TransitionBack(duration_s=10.0),
            Hover(duration_s=5.0, ramp_s=4.0),
        )
    )
    controller = figure7_controller(pogo, section_curves("naca0012"), path=path, rate_hz=10.0)
    modes, xs = [], []
    for time_s in np.arange(0.0, path.duration_s, 0.1):
        here = path.sample(float(time_s))
        (x, z), (vx, vz) = here.position_m, here.velocity_m_s
        wing_borne = math.hypot(vx, vz) > controller.transitions.wing_speed_m_s
        pitch = math.atan2(vz, vx) + 0.07 if wing_borne else math.pi / 2
        state = VehicleState(
            float(time_s),
            np.array([x, 0.0, -z]),
            np.array([vx, 0.0, -vz]),
            desired_quaternion(pitch),
            np.zeros(3),
            0.0,
            0.0,
            0.0,
            1.0,
            500.0,
        )
        controller.act(float(time_s), state)
        modes.append(controller.telemetry()["mode"])
        xs.append(x)
    pull_up = [i for i, m in enumerate(modes) if m == MODES.index("pull_up")]
    assert pull_up, "no pull-up"
    # The stop: where the path's forward speed falls below REST_SPEED_M_S for good (its last
    # few cm at creeping speed do not count), found on a 1 ms grid.
    grid = path.sample_arrays(np.arange(0.0, path.duration_s, 0.001))
    moving = np.flatnonzero(np.abs(grid["x_dot_m_s"]) >= REST_SPEED_M_S)
    stop_x = float(grid["x_m"][moving[-1] + 1])
    distance = controller.transitions.pull_up_distance_m
    # The first tick within the distance: 1 m, a 10 Hz tick at 10 m/s, past its start;
    # 0.01 m: the controller finds the stop on a 0.1 s grid.
    assert stop_x - distance - 0.01 <= xs[pull_up[0]] < stop_x - distance + 1.0
