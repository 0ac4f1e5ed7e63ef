"""The 6-DOF Fig. 7 flight: MuJoCo, full-envelope aerodynamics, the paper's path.

:func:`~tailsitter.paths.figure7_path`, the path the point-mass reproduction
(test_longitudinal.py) flies within +-0.1 m, flown from standing on the ground
(``InitialState()``) to standing on the ground again by
:func:`~tailsitter.control.trajectory_policy.figure7_controller`: Eqs. 43-46 solved with the plant's
own trimmed strip loads, commanding the quaternion attitude loop (Eqs. 25-27), with
``aero="full"`` and the Sheldahl & Klimas NACA 0012 sections at Re 3.6e5.

One 350 s run of the built-in scenario ``fig7_transition_6dof`` (about 90 s of wall time,
outputs included) shared by the module's tests. Errors are taken against the path itself
(``x_cmd_m``, ``z_cmd_m``, what the summary and the figure report). The controller tracks a
reference (``x_ref_m``, ``z_ref_m``) that is the path but where the path's airspeed crosses a
gap of the transition corridor (:mod:`tailsitter.aero.corridor`: no steady flight between
~2.8 and ~8 m/s in level flight for this Pogo), where it dashes across
(:mod:`tailsitter.control.transition_plan`); so the error against the path is the plan's own
departure from it plus the tracking error, and the tests check the two apart.

Why it cannot match the point mass in the transitions: the Pogo's elevons, in a jet whose
momentum bounds what they can do, cannot hold the stalled wing's nose-down moment between the
two branches of steady flight. Forward, it holds the thrust-borne branch's top speed, tips over
in under a second and flies ahead of the path until the path catches up; back, a wing that
cannot slow below its own branch level climbs steeply (to where the corridor has no gap) and
bleeds its speed in the climb: a zoom of ~10 m above the path, closed at the hover's closing
speed. The README gives the measured errors per segment.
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
from tailsitter.aero.corridor import gap_ends
from tailsitter.aero.sections import section_curves
from tailsitter.aero.segments import SegmentModel
from tailsitter.control.regimes import MODES
from tailsitter.control.trajectory import (
    TrajectoryGains,
    plane_loads,
    strip_command,
    trimmed_loads,
)
from tailsitter.control.trajectory_policy import (
    TrajectoryController,
    figure7_controller,
)
from tailsitter.errors import FieldError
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
)
from tailsitter.plant.simulator import GroundContact
from tailsitter.runner import RunResult, build_flight, fly, run
from tailsitter.safety import SafetyMonitor
from tailsitter.scenario import load_scenario

DURATION_S = 350.0  # Fig. 7's time axis
# The generator's dashes across the corridor's gaps: what this module verifies (the built-in
# scenario plans its transitions: tests/test_transition_planned.py). The scenario's success
# bounds are the planned flight's; these are the dashes' own, about 1.3 x what they fly.
DASH = [
    'controller.transition="dash"',
    "success.max_x_error_m=7.5",
    "success.max_z_error_m=12.5",
    "success.rms_x_error_m=0.8",
    "success.rms_z_error_m=1.5",
]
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
def flight(figure7_policy: TrajectoryController, tmp_path_factory: pytest.TempPathFactory) -> Flight:
    """The built-in scenario with its transitions dashed, as ``tailsitter run
    fig7_transition_6dof --set 'controller.transition="dash"'`` runs it."""
    result = run(load_scenario("fig7_transition_6dof", DASH), tmp_path_factory.mktemp("fig7_6dof"))
    # The scenario's policy, gain for gain (test_scenario.py pins the two equal).
    controller = figure7_policy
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
    assert flight.result.summary["success"]["passed"], flight.result.summary["success"]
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


def test_the_reference_leaves_the_path_only_to_cross_the_corridors_gaps(flight: Flight) -> None:
    """Where the generator's reference departs from the paper's path, and by how much, is the
    plan's (tailsitter.control.transition_plan), not the flight's: inside each crossing window
    the along-track reference lags then leads the path (never beyond the gap's speeds), and it
    meets it again at the window's end; outside the windows it is the path, to the sample."""
    c, t = flight.columns, flight.time_s
    crossings = flight.controller.reference.crossings
    assert [k.forward for k in crossings] == [True, False]
    inside = np.zeros(t.size, dtype=bool)
    for k in crossings:
        inside |= flight.between(*k.window_s)
    # (1e-9 m: the path sampled one time at a time and vectorised differ in the last bit.)
    np.testing.assert_allclose(c["x_ref_m"][~inside], flight.reference["x_m"][~inside], rtol=0, atol=1e-9)
    np.testing.assert_allclose(c["z_ref_m"], flight.reference["z_m"], rtol=0, atol=1e-9)  # the path's
    for k in crossings:
        # At the window's end, the shaped x meets the path (the start was solved for it).
        t1 = k.window_s[1]
        assert k.x_at(t1)[0] == pytest.approx(flight.path.sample(t1).position_m[0], abs=1e-3)
    # The forward dash: held at the thrust-borne branch's top until the dash, which starts after
    # the path has passed that speed and ends on the wing-borne branch.
    forward = crossings[0]
    _, t_start, t_end = _span(flight, 2)  # the transition
    assert t_start < forward.window_s[0] < forward.start_s < forward.end_s < forward.window_s[1] < t_end


def test_transitions_track_the_reference(flight: Flight) -> None:
    """Against its reference the 6-DOF vehicle is within the wing-borne band in x everywhere but
    the dashes themselves (where no steady flight exists to follow it) and the zoom that follows
    the pull-up (rejoined at the hover's closing speed): the errors against the paper's path in
    the transitions are the plan's, not the controller's."""
    c = flight.columns
    forward, back = flight.controller.reference.crossings
    ex = c["x_m"] - c["x_ref_m"]
    # Outside the dashes and 3 s after each (the dash's speed overshoot settling at the wing-borne
    # loop's 1.2 rad/s: (1 + w t) exp(-w t) = 0.13 after 3 s), 0.5 m.
    calm = ~(flight.between(forward.start_s, forward.end_s + 3.0) | flight.between(back.start_s, DURATION_S))
    assert float(np.max(np.abs(ex[calm]))) <= 0.5
    # The forward dash, centred on the path's own crossing: the path's x error stays within the
    # plan's offset plus the dash's overshoot, 2 m (measured 3.6 m against the path).
    inside = flight.between(*forward.window_s)
    planned = np.abs(c["x_ref_m"] - flight.reference["x_m"])[inside].max()
    assert float(np.max(np.abs(flight.x_error_m[inside]))) <= planned + 2.0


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
    # 1.5 m: the dash ends on the wing-borne branch faster than the reference and sinking (the
    # thrust held the height at a pitch falling through the stall); the wing-borne loop, at
    # its angle-of-attack limit, stops the sink within 1.3 m (measured). A stall-out in the
    # handover, weight on neither, would drop it 4 m in 0.9 s.
    _, _, z_max, z_rms = _errors(flight, 2)
    assert z_max <= 1.5
    assert z_rms <= 0.5


def test_the_pull_up_stays_out_of_the_gap(flight: Flight, pogo: VehicleParams, aero: SegmentModel) -> None:
    """Back from the wing the vehicle never flies a state the corridor says it cannot hold: at
    every tick of the pull-up its (airspeed, climb) lies on one of the two branches (above the
    wing-borne one's speed, or below the thrust-borne one's) or on a climb with no gap. So it
    zooms: above the path, never below it by more than the wing-borne band; then, nose high,
    it closes the height at the hover's closing speed and rejoins the path for the descent."""
    c = flight.columns
    table = flight.controller.branches
    pull_up = flight.mode_is("pull_up")
    speed = flight.airspeed_m_s[pull_up]
    climb = np.arctan2(-c["v_down_m_s"][pull_up], c["v_north_m_s"][pull_up])
    for v, g in zip(speed, climb, strict=True):
        here = table.at(float(g))
        if here is not None:
            # 0.3 m/s: the branch ends are found to 0.02 m/s and interpolated across 10 deg.
            assert v >= here.wing_speed_m_s - 0.3 or v <= here.thrust_speed_m_s + 0.3
    back = flight.controller.reference.crossings[1]
    after = flight.between(back.start_s, _span(flight, 7)[2])  # to the descent's end
    assert float(flight.z_error_m[after].min()) >= -0.5  # a zoom, not a fall
    # Rejoined for the descent's second half: the paper's band in z, 0.2 m in x as at touchdown.
    _, d0, d1 = _span(flight, 7)
    late = flight.between(0.5 * (d0 + d1), d1)
    assert float(np.max(np.abs(flight.z_error_m[late]))) <= 0.1
    assert float(np.max(np.abs(flight.x_error_m[late]))) <= 0.2


def test_no_stall_out(flight: Flight) -> None:
    """Stall-out, quantified: the wing never stalls wing-borne and the attitude never departs.

    Wing-borne the outer wing sees the freestream at ``pitch - gamma`` (no slipstream, no
    rotation to speak of): it stays below the section's lift peak (10 deg at Re 3.6e5), but
    for the first SUDDEN_S of the handover (the dash leaves the flight path below the nose),
    and the airspeed stays above the wing-borne branch's slowest level flight. The pitch
    follows its command in every regime once settled, 1 s after each change (five of the
    attitude loop's time constants, and the nose-up slew out of the zoom with the elevator at
    its stop while the wing still flies at 3-4 m/s).
    """
    c, t = flight.columns, flight.time_s
    ts = flight.controller.transitions
    section = section_curves("naca0012")
    grid = np.linspace(0.0, 20.0 * DEG, 2001)
    lift_peak = float(grid[np.argmax(section.cl_array(grid))])
    wing = flight.mode_is("wing")
    handover = float(t[wing][0])
    settled_wing = wing & (t > handover + SUDDEN_S)
    assert float(flight.alpha_rad[settled_wing].max()) < lift_peak
    assert float(flight.alpha_rad[wing].min()) > -ts.alpha_limit_rad  # never pushed over
    level = flight.controller.branches.at(0.0)
    assert level is not None
    assert float(flight.airspeed_m_s[wing].min()) >= level.wing_speed_m_s
    error = np.abs(c["pitch_rad"] - c["pitch_cmd_rad"])
    modes = c["mode"]
    changes = t[np.flatnonzero(np.diff(modes) != 0) + 1]
    settled = np.ones(t.size, dtype=bool)
    for change in changes:
        settled &= ~flight.between(change, change + 1.0)
    # 5 deg: the dashes' ramps (the tip-over's 1.25 rad/s against the 10 rad/s loop: 7 deg at
    # its peak rate, fed forward) and the zoom's bleed.
    assert float(error[settled & ~flight.mode_is("landed")].max()) <= 5.0 * DEG
    # Wing-borne and settled, the pitch is the loop's: 0.5 deg.
    assert float(error[wing & (t > handover + 3.0)].max()) <= 0.5 * DEG
    assert float(c["pitch_rad"].min()) >= ts.wing_pitch_floor_rad  # no dive
    # No runaway rotation about any axis: a departure spins at 5-10 rad/s; the dashes turn the
    # nose at up to twice their ramp's 1.25 rad/s mean.
    for axis in ("p", "q", "r"):
        assert float(np.max(np.abs(c[f"{axis}_body_rad_s"]))) <= 4.0
    # The gap is crossed fast: the dash ends on the wing-borne branch within its planned time.
    forward = flight.controller.reference.crossings[0]
    tip = t[flight.mode_is("tip_over")]
    assert tip[-1] - tip[0] <= forward.duration_s + 0.02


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
    propeller) until the wing flies; there the wing takes the weight and the thrust falls to
    what the excess speed allows (almost none): more than half of it within SUDDEN_S of the
    handover, ten times what the path explains (the paper's mechanism, the lift re-attaching,
    is here the handover's). Level to vertical: the pull-up's thrust, holding its entry speed
    up the climb, falls to nothing as the climb is reached and gravity bleeds the speed: more
    than half of it within SUDDEN_S, again ten times what the path asks.
    """
    g = pogo.environment.gravity_m_s2
    mass = pogo.mass.mass_kg
    path = flight.path
    handover = _first(flight, "wing")
    fall, before = _largest_fall(flight, handover - SUDDEN_S, handover + SUDDEN_S)
    assert before == pytest.approx(pogo.max_thrust_n, rel=0.01)  # the tip-over's full thrust
    assert fall >= 0.5 * before
    assert fall >= 10 * _drag_free_change(path, mass, g, handover - SUDDEN_S, handover + SUDDEN_S)
    t = flight.time_s
    zoom = t[flight.mode_is("pull_up")]
    thrust = flight.columns["thrust_n"][flight.mode_is("pull_up")]
    # The bleed's start: the pull-up's largest fall within SUDDEN_S.
    best = (0.0, 0.0, 0.0)
    for i in range(zoom.size):
        j = int(np.searchsorted(zoom, zoom[i] + SUDDEN_S))
        drop = float(thrust[i] - thrust[i:j].min())
        if drop > best[0]:
            best = (drop, float(thrust[i]), float(zoom[i]))
    fall, before, at = best
    assert fall >= 0.5 * before
    assert fall >= 0.1 * pogo.weight_n
    assert fall >= 10 * _drag_free_change(path, mass, g, at, at + SUDDEN_S)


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
    # The summary's errors are the path's: the zoom above it, not the reference's.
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


# --- model error: the plant 10% lighter than the policy's model ---------------------------


@pytest.fixture(scope="module")
def light_flight(pogo: VehicleParams) -> tuple[dict[str, NDArray[np.float64]], GroundContact]:
    """The tested policy, designed on the nominal Pogo, flying a plant 10% lighter: the
    scenario's (test_scenario.py pins it to figure7_controller's, gain for gain; its strip
    evaluations compiled, bit-identical) under ``model_error``, in the Python loop."""
    light = with_overrides(pogo, {"mass.mass_kg": 0.9 * pogo.mass.mass_kg}, "test")
    scenario = load_scenario(
        "fig7_transition_6dof", [*DASH, f"model_error.overrides.mass.mass_kg={light.mass.mass_kg!r}"]
    )
    sim, policy = build_flight(scenario, scenario.vehicle_params())
    assert sim.params == light
    assert scenario.vehicle_params() == pogo
    log = fly(sim, policy, DURATION_S, monitor=SafetyMonitor(sim))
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


CRUISE_END_S = 165.0  # Fig. 7's level flight ends at 163 s, the pull-up at 167 s
EARLY_STALL = [*DASH, "model_error.reynolds=1.6e5"]  # the plant's wing: NACA 0012 at Re 1.6e5


def test_stall_protection_recovers_a_wing_that_stalls_earlier() -> None:
    """The policy, designed on the Re 3.6e5 wing (lift peak 10 deg), flying a plant whose wing
    has Re 1.6e5's (Sheldahl & Klimas: CL 0.85 at 9 deg, 0.13 at 10 deg, the peak at 9 deg, on
    the policy's 9 deg limit). The tip-over hands over at the limit with the flight path still
    falling; on this wing that is a stall, and the moment cancellation, the design wing's,
    expects lift behind the CM that is not there: the nose rises past its command, deeper
    into the stall. The stall protection lowers the pitch bound by the integral of the
    measured excess. Without it (``stall_relief_per_s = 0``) the same plant dives into the
    ground before 105 s; with it the outer wing is back below this wing's peak within
    SUDDEN_S of the handover, the protection winds out, and the cruise holds the paper's band.
    """
    section = section_curves("naca0012", reynolds=1.6e5)
    grid = np.linspace(0.0, 20.0 * DEG, 2001)
    peak = float(grid[np.argmax(section.cl_array(grid))])
    assert peak == pytest.approx(9.0 * DEG, abs=0.05 * DEG)
    unprotected = run(
        load_scenario(
            "fig7_transition_6dof",
            [*EARLY_STALL, "controller.transitions.stall_relief_per_s=0", "simulation.duration_s=105"],
        ),
        None,
    )
    assert unprotected.status == "crashed"
    result = run(
        load_scenario("fig7_transition_6dof", [*EARLY_STALL, f"simulation.duration_s={CRUISE_END_S}"]), None
    )
    assert result.status == "ok", result.message
    c = result.columns
    t = c["time_s"]
    gamma = np.arctan2(-c["v_down_m_s"], c["v_north_m_s"])  # the path's plane is north-up
    alpha = c["pitch_rad"] - gamma
    wing = c["mode"] == MODES.index("wing")
    handover = float(t[wing][0])
    relief = c["stall_relief_rad"]
    assert float(relief[wing & (t < handover + SUDDEN_S)].max()) > 1.0 * DEG  # it acted
    assert float(alpha[wing & (t > handover + SUDDEN_S)].max()) < peak
    assert float(relief[wing & (t > handover + 5.0)].max()) == 0.0  # wound out, alpha below 9
    # The cruise (103-163 s) within the paper's 0.5 m, as the nominal plant's: the generator
    # takes the lift this wing lacks for a height error and pitches for it.
    cruise = (t >= 103.0) & (t < 163.0)
    assert float(np.abs(c["z_error_m"][cruise]).max()) <= 0.5


# --- the plan: where the path crosses the corridor's gaps --------------------------------


def _plan_of(pogo: VehicleParams, path: LongitudinalPath) -> TrajectoryController:
    return figure7_controller(pogo, section_curves("naca0012"), path=path)


def test_the_forward_dash_holds_the_thrust_borne_branchs_top(
    pogo: VehicleParams, aero: SegmentModel, figure7_policy: TrajectoryController
) -> None:
    """The Fig. 7 path's forward window opens where the path's airspeed passes the top of the
    nose-high branch (found here directly on the corridor, with the policy's margins), the
    reference holds that speed (it never asks for more while nose high) and the dash ramps the
    pitch from that branch's end to the wing-borne end's, at the crossing rate."""
    controller = figure7_policy
    ts = controller.transitions
    forward = controller.reference.crossings[0]
    level = gap_ends(pogo, aero, 0.0, throw_fraction=ts.throw_fraction, stall_margin_rad=ts.stall_margin_rad)
    assert level is not None
    hold = forward.x_at(forward.start_s)[1]
    # 0.1 m/s: the window opens at the path's own climb (0.4 m/s blending out), the ends are
    # interpolated between the level ones and those 10 deg up.
    assert hold == pytest.approx(level.thrust_borne.speed_m_s, abs=0.1)
    x_speed, t0 = forward.profile[2], forward.window_s[0]
    held = [v for t, v in zip(forward.profile[0], x_speed, strict=True) if t0 + 1.5 <= t <= forward.start_s]
    assert max(held) - min(held) < 1e-9  # a hold
    a, b = forward.pitch_rad
    assert (a, b) == pytest.approx((level.thrust_borne.pitch_rad, level.wing_borne.pitch_rad), abs=0.02)
    assert forward.duration_s == pytest.approx(abs(b - a) / ts.crossing_pitch_rate_rad_s, rel=1e-9)


def test_a_change_of_cruise_speed_crosses_nothing(pogo: VehicleParams) -> None:
    """Slowing from 12 to 10 m/s on the wing stays on the wing-borne branch: no crossing."""
    path = LongitudinalPath(
        (
            Hover(duration_s=1.0),
            Climb(rate_m_s=0.4, height_m=4.0, ramp_s=2.0),
            Transition(speed_m_s=12.0, duration_s=16.0),
            Level(speed_m_s=12.0, distance_m=200.0),
            Level(speed_m_s=10.0, distance_m=300.0, ramp_s=4.0),
            PullUp(climb_rate_m_s=1.5, duration_s=4.0),
            TransitionBack(duration_s=10.0),
            Hover(duration_s=5.0, ramp_s=4.0),
        )
    )
    crossings = _plan_of(pogo, path).reference.crossings
    assert [c.forward for c in crossings] == [True, False]
    spans = path.segment_spans()
    assert spans[2][1] < crossings[0].window_s[0] < crossings[0].window_s[1] <= spans[3][2]
    assert crossings[1].window_s[0] >= spans[4][2] - 1.0  # not in the 12-to-10 slowing


def test_a_path_that_stays_in_the_gap_is_refused(pogo: VehicleParams) -> None:
    """Levelling off at 5 m/s asks for a steady flight this Pogo has not got: one clear line."""
    path = LongitudinalPath(
        (
            Hover(duration_s=1.0),
            Climb(rate_m_s=0.4, height_m=4.0, ramp_s=2.0),
            Transition(speed_m_s=5.0, duration_s=10.0),
            Level(speed_m_s=5.0, distance_m=50.0),
        )
    )
    with pytest.raises(FieldError, match=r"inside the corridor's gap .* does not cross it"):
        _plan_of(pogo, path)
