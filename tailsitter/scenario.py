"""Scenario files: the documented TOML schema, loading, validation and ``--set`` overrides.

A scenario says which vehicle flies, for how long, from where, under which controller and
reference, and what is recorded. It is validated once on load into frozen dataclasses (so
it pickles, for sweeps); every unknown key, wrong type, out-of-range value, missing file and
TOML syntax error is one :class:`~tailsitter.errors.InputError` naming the file, the key
(and the line where it can be found) and what was expected. Nothing is ever evaluated.

The schema, table by table (every key optional unless marked required)::

    name = "fig4-hover"            # default: the file's stem
    description = "..."            # required: which figure it reproduces, with which model

    [vehicle]
    model = "pogo"                 # a built-in vehicle or a .toml path (relative to this file)
    [vehicle.overrides]            # any vehicle parameter, as in the vehicle file
    mass.mass_kg = 0.4

    [model_error]                  # the flown vehicle only (every controller keeps the above)
    reynolds = 1.6e5               # its NACA 0012 table (default: simulation.reynolds)
    [model_error.overrides]        # its parameters, as in [vehicle.overrides]
    mass.mass_kg = 0.315

    [simulation]
    duration_s = 45.0              # required
    timestep_s = 0.001             # physics step, 1e-5 to 0.01 s (docs/timestep.md: how coarse holds)
    integrator = "implicitfast"    # or "implicit"; "rk4" (steps under 1.4 ms), "euler" (under 1 ms)
    seed = 0                       # seeds every random choice of the scenario
    aero = "hover"                 # "hover" (the paper's Sec. II), "full" (full envelope), "none"
    sections = "naca0012"          # section curves of the full model: "naca0012" or "generic"
    reynolds = 3.6e5               # the NACA 0012 table's column (one of the eleven)
    wind_ned_m_s = [0, 0, 0]       # steady wind (full aerodynamics only): the air's velocity, NED
    plant = "mujoco"               # or "longitudinal": the paper's own point-mass model (Sec. IV)
    max_physics_steps = 10000000   # duration / timestep may not exceed it (raise it on purpose)
    backend = "native"             # the aerodynamics compiled (bit-identical), or "python"

    [initial]
    on_ground = true               # standing on its feet (then altitude is ignored)
    north_m = 0.0, east_m = 0.0, altitude_m = 0.0
    velocity_ned_m_s = [0, 0, 0], body_rates_rad_s = [0, 0, 0]
    heading_deg = 0.0              # azimuth of the belly, clockwise from north
    tilt_deg = 0.0                 # nose off the vertical ...
    tilt_toward_deg = 0.0          # ... leaning toward this azimuth
    random_tilt_max_deg = 0.0      # > 0: tilt drawn from the seed, uniform in [0, max], any azimuth
    random_heading_max_deg = 0.0   # > 0: heading drawn from the seed, uniform in [-max, max]
    throttle = 0.3                 # motor state at t = 0; default: 0 on the ground, hover trim aloft

    [controller]
    kind = "hover"                 # "hover", "attitude_hold" or "trajectory"
    rate_hz = 100.0                # a whole multiple of the physics step
    schedule_on_thrust = false     # attitude gains scaled by hover thrust / thrust
    [controller.attitude]          # Eq. 27 gains by pole placement, or k1 and k2 given directly
    natural_frequency_rad_s = [10.0, 10.0, 6.0]
    damping_ratio = [0.8, 0.8, 0.8]
    [controller.position]          # Eq. 29 gains by pole placement, and the tilt limit
    natural_frequency_rad_s = 0.8, damping_ratio = 0.9, tilt_limit_deg = 20.0
    ki_per_s3 = 0.09               # position integral; default 0, or 0.1 of its bound (aero = "full")
    edge_on_speed_m_s = 1.0        # span into the air-relative motion above; default inf, or 1 (full)
    heading_rate_deg_s = 60.0      # the edge-on heading's slew
    max_air_speed_m_s = 2.8        # pace the reference to this air-relative speed and ...
    max_sink_m_s = 1.0             # ... this sink; default none, or 2.8 and 1.0 (full)
    [controller.altitude]          # PID in m/s^2 per m, per m s, per m/s
    kp_per_s2 = 2.25, ki_per_s3 = 0.5, kd_per_s = 2.7

    [[reference.waypoints]]        # hover: be at rest here at time_s
    time_s = 0.0, north_m = 0.0, east_m = 0.0, altitude_m = 0.0, heading_rad = 0.0

    [reference]                    # trajectory: a longitudinal path from the start position
    path_heading_deg = 0.0         # the path's x axis, clockwise from north (z is up)
    [[reference.segments]]         # kinds: hover, climb, descent, transition, level, pull_up,
    kind = "climb"                 #   transition_back (tailsitter/paths.py says each one's keys)
    rate_m_s = 0.4, height_m = 32.0, ramp_s = 4.0

    [controller.trajectory]        # Eq. 42's gains and the 6-DOF policy's additions
    generator = "point_mass"       # or "strip_model": the plant's own loads (aero = "full")
    kp_per_s2 = 1.44, kd_per_s = 2.4, pitch_gain_per_s = 10.0 (point-mass plant only)
    closing_speed_limit_m_s, hover_kp_per_s2, hover_kd_per_s, hover_ki_per_s3, pitch_rate_limit_rad_s
    attitude_integral_per_s = [0.5, 0.5, 0.5]   # per axis, times k1, per second
    [controller.transitions]       # the strip model's flight regimes (TransitionManeuvers)
    crossing_pitch_rate_rad_s = 1.25, throw_fraction = 0.9, alpha_limit_deg = 9.0, ...
    [controller]
    transition = "dash"            # the strip model's tip-overs: "dash" (across the corridor's
                                   # gaps, control/transition_plan.py) or "planned" (optimised on
                                   # the full model and tracked, tailsitter/planning)
    transition_back = "dash"       # its transitions back, likewise (default: as transition)
    [controller.planner]           # how "planned" plans (tailsitter/planning/settings.py says each key)
    aileron_reserve = 0.1, knot_s = 0.05, position_weight = 20.0, ...
    segment_tolerance_m = [1.0, 0.5], other_tolerance_m = [0.5, 0.5]  # (x, z): the round kept
    free_timing_rate = 0.0         # > 0: the path measured at the plan's own clock (tip-overs)
    [controller.planner.transition_back]  # the transitions back's own terms (BackTerms)
    stall_alpha_deg = 7.5, stall_weight = 1e6, stall_speeds_m_s = [3.0, 5.0], command_rate_weight = 10.0
    segment_tolerance_m = [3.0, 5.0], free_timing_rate = 0.0
    guess = "flight"               # or "flare", "zoom", "descent" (a guide, guess_height_m = 3.0)
    [controller.tracker]           # the planned tracker (TrackerWeights, tailsitter/planning/plan.py)
    position = 20.0, velocity = 4.0, pitch = 40.0, pitch_rate = 1.0, thrust = 20.0, elevator = 10.0,
    smoothing_s = 0.25, alpha = 1e4, alpha_speeds_m_s = [4.0, 6.0]   # alpha: tip-overs only
    takeover_s = 1.0               # the bumpless takeover's fade of the first tick's error
    stall_guard_deg = 8.5, stall_guard_speeds_m_s = [5.0, 7.0], stall_guard_gain = 4.0  # backs only
    saturation_thrust_gain = 3.0   # backs only: thrust per rad of elevator asked past the throw

    [wind]                         # moving air (aero = "full" only); tailsitter/wind.py
    speed_6m_m_s = 2.0             # mean wind at 6 m (the standard's W20), blowing from ...
    from_deg = 0.0                 # ... this azimuth, clockwise from north
    profile = "log"                # "uniform", "log" or "power" shear (roughness_m, power_exponent)
    turbulence = "dryden"          # or "none": MIL-F-8785C low-altitude, from speed_6m_m_s
    turbulence_altitude_m = 10.0   # where its intensities and scale lengths are taken
    turbulence_airspeed_m_s = 2.0  # frozen-turbulence speed; default the mean wind (>= 1 m/s)
    [[wind.gusts]]                 # 1-cosine gusts (MIL-F-8785C Sec. 3.7.4)
    start_s = 20.0, velocity_ned_m_s = [3, 0, 0], length_m = 10.0, penetration_speed_m_s = 5.0
    hold_s = 0.0                   # then it dies away again; default inf (it stays)

    [sensors]                      # the vehicle file's [sensors] (IMU, GNSS, barometer, magnetometer)
    enabled = true                 # sample and record them, and run the estimator beside the truth
    [controller]
    state_source = "estimate"      # what the controller is given: "truth" (default) or the
                                   # estimator's state (needs sensors; turns them on)
    wind_knowledge = "mean"        # the wind it is told: the steady mean (default), or "measured"
                                   # (the air itself, turbulence and gusts: ideal air data)
    inner = "model"                # the attitude loop: "model" (Eqs. 25-27, the model's moments
                                   # cancelled) or "indi" (incremental: tailsitter/control/indi.py;
                                   # for kind = "hover" the position loop is incremental too)
    [controller.indi]              # inner = "indi" only; its poles are [controller.attitude]'s
    filter_cutoff_hz = 8.0         # the rates' and actuators' low-pass (below rate_hz / 2)
    force_filter_cutoff_hz = 2.0   # the external-force (wind and gust) estimate's low-pass
    surface_force_cutoff_hz = 0.1  # the surfaces' steady force fed back; default 0.1, or 1 (full)
    lever_scale = 4.0              # the flat output's levers over the model's; default 4, or 2 (full)
    position_natural_frequency_rad_s = 1.2, position_damping_ratio = 0.9  # horizontal loop's poles
    effectiveness_scale = [1.0, 1.0, 1.0]  # the effectiveness assumed, times the model's
    max_rate_rad_s = 6.0           # the rate command's limit per axis (default none)

    [record]
    rate_hz = 100.0                # default: every control tick
    rerun = true, csv = true, plot = true
    reproduces_paper = false       # true: the figure's title names the paper's figure it reproduces

    [success]                      # what counts as a success beyond "did not crash"; each an
    max_position_error_m = 1.0     # upper bound on a tracking metric (tailsitter/criteria.py
    rms_position_error_m = 0.3     # lists them: max/rms position, x and z errors, attitude
                                   # settling, final attitude error, reference lag)
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any, Literal

import numpy as np

from tailsitter import quaternion as quat
from tailsitter import resources, schema
from tailsitter.aero.sections import available_reynolds
from tailsitter.control.hover import AltitudeGains
from tailsitter.control.indi import IndiSettings
from tailsitter.control.regimes import TransitionManeuvers
from tailsitter.control.trajectory import TrajectoryGains
from tailsitter.criteria import SuccessCriteria
from tailsitter.errors import FieldError, InputError
from tailsitter.params import VehicleParams, load_vehicle, with_overrides
from tailsitter.paths import LongitudinalPath, path_from_tables
from tailsitter.planning.plan import TrackerWeights
from tailsitter.planning.settings import PlannerSettings
from tailsitter.state import InitialState
from tailsitter.waypoints import Waypoint, WaypointSchedule
from tailsitter.wind import W20_HEIGHT_M, WindField


@dataclasses.dataclass(frozen=True)
class VehicleSpec:
    model: str = "pogo"
    overrides: schema.Settings = dataclasses.field(default_factory=schema.Settings)


@dataclasses.dataclass(frozen=True)
class ModelErrorSpec:
    """Model error: how the flown vehicle differs from the one every controller is designed on.

    ``overrides`` are vehicle parameters of the plant only (as in ``[vehicle.overrides]``);
    ``reynolds`` is the plant's NACA 0012 table (default: ``simulation.reynolds``, the design's).
    """

    overrides: schema.Settings = dataclasses.field(default_factory=schema.Settings)
    reynolds: float | None = schema.spec(None, gt=0.0)

    def __post_init__(self) -> None:
        if self.reynolds is not None:
            _check_reynolds(self.reynolds)


def _check_reynolds(reynolds: float) -> None:
    known = available_reynolds()
    if not any(math.isclose(reynolds, re, rel_tol=1e-6) for re in known):
        listed = ", ".join(f"{re:.3g}" for re in known)
        raise FieldError("reynolds", f"no NACA 0012 table at {reynolds:.3g}; expected one of: {listed}")


@dataclasses.dataclass(frozen=True)
class SimulationSpec:
    duration_s: float = schema.spec(gt=0.0, le=7200.0)
    # At least 10 us: 100 times finer than the default, far below the fastest dynamics (the
    # servos at 50 rad/s); a 45 s flight at 1e-9 s would take days.
    timestep_s: float = schema.spec(0.001, ge=1e-5, le=0.01)
    # MuJoCo's. RK4 and Euler treat the servos' 2000 rad/s pole (plant/model.py) explicitly:
    # stable below 1.39 and 1 ms only; implicitfast and implicit at any step (docs/timestep.md).
    integrator: Literal["implicitfast", "implicit", "rk4", "euler"] = "implicitfast"
    seed: int = schema.spec(0, ge=0)
    aero: Literal["hover", "full", "none"] = "hover"
    sections: Literal["naca0012", "generic"] = "naca0012"
    reynolds: float = schema.spec(3.6e5, gt=0.0)
    wind_ned_m_s: tuple[float, float, float] = schema.spec((0.0, 0.0, 0.0), ge=-50.0, le=50.0)
    plant: Literal["mujoco", "longitudinal"] = "mujoco"
    backend: Literal["native", "python"] = "native"
    # A run's physics steps (duration / timestep) are capped unless raised on purpose: the
    # default admits the longest duration at the default step (7.2 M), not hours of stepping.
    max_physics_steps: int = schema.spec(10_000_000, ge=1)

    def __post_init__(self) -> None:
        steps = self.duration_s / self.timestep_s
        if steps > self.max_physics_steps:
            raise FieldError(
                "duration_s",
                f"{self.duration_s:g} s at {self.timestep_s:g} s steps is {steps:.3g} physics steps, "
                f"more than simulation.max_physics_steps = {self.max_physics_steps} (raise it to fly this)",
                related=("timestep_s", "max_physics_steps"),
            )
        _check_reynolds(self.reynolds)


@dataclasses.dataclass(frozen=True)
class InitialSpec:
    on_ground: bool = True
    north_m: float = schema.spec(0.0)
    east_m: float = schema.spec(0.0)
    altitude_m: float = schema.spec(0.0, ge=0.0)
    velocity_ned_m_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    body_rates_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    heading_deg: float = schema.spec(0.0, ge=-360.0, le=360.0)
    tilt_deg: float = schema.spec(0.0, ge=0.0, le=180.0)
    tilt_toward_deg: float = schema.spec(0.0, ge=-360.0, le=360.0)
    random_tilt_max_deg: float = schema.spec(0.0, ge=0.0, le=180.0)
    random_heading_max_deg: float = schema.spec(0.0, ge=0.0, le=180.0)
    throttle: float | None = schema.spec(None, ge=0.0, le=1.0)


@dataclasses.dataclass(frozen=True)
class AttitudeDesign:
    """Eq. 27's gains: pole placement from natural frequencies and damping, or given."""

    natural_frequency_rad_s: tuple[float, float, float] = schema.spec((10.0, 10.0, 6.0), gt=0.0)
    damping_ratio: tuple[float, float, float] = schema.spec((0.8, 0.8, 0.8), gt=0.0)
    k1: tuple[float, float, float] | None = None
    k2: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if (self.k1 is None) != (self.k2 is None):
            raise FieldError("k1" if self.k1 is None else "k2", "give both k1 and k2, or neither")


@dataclasses.dataclass(frozen=True)
class PositionDesign:
    """Eq. 29's k3, k4 by pole placement (k3 = w^2 / g, k4 = 2 zeta w / g), the tilt limit, and
    the full-envelope additions (:mod:`tailsitter.control.hover`).

    ``ki_per_s3``: the position integral, m/s^2 per m s (below Routh-Hurwitz's
    ``w^2 (2 zeta w)``); ``edge_on_speed_m_s``: above this air-relative speed the span turns
    into the motion (``inf``: never), the heading slewing at ``heading_rate_deg_s``;
    ``max_air_speed_m_s`` and ``max_sink_m_s``: the reference slowed to keep within them
    (:class:`~tailsitter.control.hover.ReferencePace`). Left out, each follows the
    aerodynamics (:meth:`integral_per_s3`, :meth:`edge_on_speed`, :meth:`pace`): off with the
    paper's hover model (its Eq. 29 exactly), on with ``aero = "full"``.
    """

    natural_frequency_rad_s: float = schema.spec(0.8, gt=0.0, le=5.0)
    damping_ratio: float = schema.spec(0.9, gt=0.0, le=5.0)
    tilt_limit_deg: float = schema.spec(20.0, gt=0.0, lt=90.0)
    ki_per_s3: float | None = schema.spec(None, ge=0.0)
    edge_on_speed_m_s: float | None = schema.spec(None, gt=0.0)
    heading_rate_deg_s: float = schema.spec(60.0, gt=0.0, le=360.0)
    max_air_speed_m_s: float | None = schema.spec(None, gt=0.0)
    max_sink_m_s: float | None = schema.spec(None, gt=0.0)

    def __post_init__(self) -> None:
        bound = self.routh_hurwitz_bound_per_s3
        if self.ki_per_s3 is not None and self.ki_per_s3 >= bound:
            raise FieldError("ki_per_s3", f"expected less than w^2 * 2 zeta w = {bound:.4g} (Routh-Hurwitz)")

    @property
    def routh_hurwitz_bound_per_s3(self) -> float:
        """``(g k3)(g k4) = w^2 (2 zeta w)``: the integral gain the PID loop stays stable below."""
        w = self.natural_frequency_rad_s
        return w * w * 2.0 * self.damping_ratio * w

    def integral_per_s3(self, aero: str) -> float:
        """The integral gain flown: the one given, else none with the paper's hover model and
        :data:`FULL_MODEL_INTEGRAL_FRACTION` of the Routh-Hurwitz bound with ``aero = "full"``."""
        if self.ki_per_s3 is not None:
            return self.ki_per_s3
        return FULL_MODEL_INTEGRAL_FRACTION * self.routh_hurwitz_bound_per_s3 if aero == "full" else 0.0

    def pace(self, aero: str) -> tuple[float, float]:
        """The reference pacing flown (max air-relative speed, max sink), m/s: each as given,
        else none (inf) with the paper's hover model and :data:`FULL_MODEL_PACE_M_S` with
        ``aero = "full"``."""
        air, sink = FULL_MODEL_PACE_M_S if aero == "full" else (math.inf, math.inf)
        return (
            air if self.max_air_speed_m_s is None else self.max_air_speed_m_s,
            sink if self.max_sink_m_s is None else self.max_sink_m_s,
        )

    def edge_on_speed(self, aero: str) -> float:
        """The edge-on speed flown, m/s: the one given, else never (inf) with the paper's hover
        model and :data:`FULL_MODEL_EDGE_ON_SPEED_M_S` with ``aero = "full"``."""
        if self.edge_on_speed_m_s is not None:
            return self.edge_on_speed_m_s
        return FULL_MODEL_EDGE_ON_SPEED_M_S if aero == "full" else math.inf


# The full model's defaults for the hover position loop (see tailsitter/control/hover.py).
# Reference pacing: edge-on, the rudder reaches its throw trimmed at 3.8 m/s of air-relative
# speed; 1 m/s below it leaves the attitude loop room to manoeuvre and to meet turbulence.
# Tail first the aileron keeps 0.50 of its power at 0.77 m/s of sink, 0.21 at 1.0 and none at
# 1.14 (tailsitter.control.attitude.tail_first_sink_limit); 1.0 m/s, the other channels
# keeping most of theirs, cuts the motor after Fig. 4's 12 m descent at 47.6 s, not 42.
FULL_MODEL_PACE_M_S = (2.8, 1.0)
# A tenth of the bound: with the air force fed forward the integral only trims what the model
# misses, and there it should not cost the PD its damping (w = 0.8, zeta = 0.9: poles at
# -0.79 and -0.33 +- 0.15j rad/s, against the PD's -0.72 +- 0.35j).
FULL_MODEL_INTEGRAL_FRACTION = 0.1
# Belly first the corridor's trims end near 3 m/s with the elevator nearly at its throw;
# turned edge-on by 1 m/s, a leg (or a wind) never gets there belly first.
FULL_MODEL_EDGE_ON_SPEED_M_S = 1.0


DEFAULT_ALTITUDE = AltitudeGains(kp_per_s2=2.25, ki_per_s3=0.5, kd_per_s=2.7)
DEFAULT_TRANSITIONS = TransitionManeuvers()
DEFAULT_PLANNER = PlannerSettings()
DEFAULT_TRACKER = TrackerWeights()
DEFAULT_INDI = IndiSettings()


@dataclasses.dataclass(frozen=True)
class TrajectoryDesign:
    """The trajectory generator (Eqs. 42-46) and what the 6-DOF policy adds around it.

    ``generator``: ``"point_mass"``, the paper's (Eqs. 43-46 on the point mass's CL, CD), or
    ``"strip_model"``, Eqs. 43-46 inverted on the plant's own full-envelope loads with the
    flight regimes of ``[controller.transitions]`` (needs ``simulation.aero = "full"``).
    ``kp``, ``kd``: Eq. 42's error dynamics (wing-borne, for the strip model);
    ``feedback_limit_m_s2`` and ``closing_speed_limit_m_s``: the clips on them (none by
    default); ``hover_kp_per_s2``, ``hover_kd_per_s``, ``hover_ki_per_s3``: the strip
    model's nose-up gains (default: kp, kd, no integral; ki below kp kd);
    ``pitch_rate_limit_rad_s``: the pitch command's slew outside the manoeuvres;
    ``pitch_gain_per_s``: Eq. 31's ``a`` of the point-mass plant; the lateral (cross-track)
    hold; the attitude loop's integral gain per axis (roll, pitch, yaw), as a fraction of k1
    per second.
    """

    generator: Literal["point_mass", "strip_model"] = "point_mass"
    kp_per_s2: float = schema.spec(1.44, gt=0.0)
    kd_per_s: float = schema.spec(2.4, gt=0.0)
    feedback_limit_m_s2: float | None = schema.spec(None, gt=0.0)
    closing_speed_limit_m_s: float | None = schema.spec(None, gt=0.0)
    hover_kp_per_s2: float | None = schema.spec(None, gt=0.0)
    hover_kd_per_s: float | None = schema.spec(None, gt=0.0)
    hover_ki_per_s3: float = schema.spec(0.0, ge=0.0)
    pitch_rate_limit_rad_s: float | None = schema.spec(None, gt=0.0)
    pitch_gain_per_s: float = schema.spec(10.0, gt=0.0, le=1000.0)
    lateral_natural_frequency_rad_s: float = schema.spec(0.8, gt=0.0, le=5.0)
    lateral_damping_ratio: float = schema.spec(0.9, gt=0.0, le=5.0)
    bank_limit_deg: float = schema.spec(20.0, gt=0.0, lt=90.0)
    attitude_integral_per_s: tuple[float, float, float] = schema.spec((0.5, 0.5, 0.5), ge=0.0, le=20.0)

    def __post_init__(self) -> None:
        try:
            self.hover_gains()
        except ValueError:  # TrajectoryGains holds the Routh-Hurwitz bound
            kp, kd = self._hover_kp_kd()
            raise FieldError(
                "hover_ki_per_s3", f"expected less than hover kp * kd = {kp * kd:.4g} (Routh-Hurwitz)"
            ) from None

    def gains(self) -> TrajectoryGains:
        """Eq. 42's gains (wing-borne ones, for the strip-model generator), with their clips."""
        return TrajectoryGains(
            self.kp_per_s2,
            self.kd_per_s,
            math.inf if self.feedback_limit_m_s2 is None else self.feedback_limit_m_s2,
            math.inf if self.closing_speed_limit_m_s is None else self.closing_speed_limit_m_s,
        )

    def hover_gains(self) -> TrajectoryGains:
        """The strip model's nose-up gains: kp, kd given (or the wing-borne ones), the same
        clips, and the nose-up integral."""
        kp, kd = self._hover_kp_kd()
        return dataclasses.replace(self.gains(), kp_per_s2=kp, kd_per_s=kd, ki_per_s3=self.hover_ki_per_s3)

    def _hover_kp_kd(self) -> tuple[float, float]:
        kp = self.kp_per_s2 if self.hover_kp_per_s2 is None else self.hover_kp_per_s2
        kd = self.kd_per_s if self.hover_kd_per_s is None else self.hover_kd_per_s
        return kp, kd


@dataclasses.dataclass(frozen=True)
class ControllerSpec:
    kind: Literal["hover", "attitude_hold", "trajectory"] = "hover"
    rate_hz: float = schema.spec(100.0, gt=0.0, le=1000.0)
    schedule_on_thrust: bool = False
    attitude: AttitudeDesign = AttitudeDesign()
    position: PositionDesign = PositionDesign()
    altitude: AltitudeGains = DEFAULT_ALTITUDE
    trajectory: TrajectoryDesign = TrajectoryDesign()
    transitions: TransitionManeuvers = DEFAULT_TRANSITIONS
    transition: Literal["dash", "planned"] = "dash"
    transition_back: Literal["dash", "planned"] | None = None
    planner: PlannerSettings = DEFAULT_PLANNER
    tracker: TrackerWeights = DEFAULT_TRACKER
    state_source: Literal["truth", "estimate"] = "truth"
    wind_knowledge: Literal["mean", "measured"] = "mean"
    inner: Literal["model", "indi"] = "model"
    indi: IndiSettings = DEFAULT_INDI

    def __post_init__(self) -> None:
        if self.inner != "indi":
            if self.indi != DEFAULT_INDI:
                raise FieldError("indi", 'used by inner = "indi" only')
            return
        if self.attitude.k1 is not None:
            raise FieldError(
                "attitude.k1",
                'inner = "indi" places its poles from natural_frequency_rad_s and damping_ratio; '
                "k1 and k2 are the model loop's gains",
            )
        if self.schedule_on_thrust:
            raise FieldError(
                "schedule_on_thrust", 'the model loop\'s gain schedule; inner = "indi" needs none'
            )
        try:
            self.indi.check_rate(self.rate_hz)
        except FieldError as error:
            raise FieldError(f"indi.{error.key}", error.message) from None

    @property
    def planned_directions(self) -> tuple[bool, ...]:
        """Which transitions are planned: True for the tip-overs, False for the transitions back."""
        back = self.transition if self.transition_back is None else self.transition_back
        return tuple(d for d, how in ((True, self.transition), (False, back)) if how == "planned")

    @property
    def plans_any(self) -> bool:
        return bool(self.planned_directions)


@dataclasses.dataclass(frozen=True)
class SensorsSpec:
    enabled: bool = False


@dataclasses.dataclass(frozen=True)
class ReferenceSpec:
    waypoints: tuple[Waypoint, ...] = ()
    hold_heading_deg: float = schema.spec(0.0, ge=-360.0, le=360.0)
    segments: tuple[schema.Settings, ...] = ()
    path_heading_deg: float = schema.spec(0.0, ge=-360.0, le=360.0)

    def schedule(self) -> WaypointSchedule:
        return WaypointSchedule(self.waypoints)

    def path(self) -> LongitudinalPath:
        """The longitudinal path of the segments (x along the heading, z up, from the start)."""
        return path_from_tables([s.as_dict() for s in self.segments])


@dataclasses.dataclass(frozen=True)
class RecordSpec:
    rate_hz: float | None = schema.spec(None, gt=0.0)
    rerun: bool = True
    csv: bool = True
    plot: bool = True
    # True: the run's figure reproduces the paper's figure of its layout (Fig. 4 for hover
    # flights, Figs. 7 and 8 for transitions) and its title says so; a figure that only borrows
    # the layout (a hover in turbulence, another path) is titled by its scenario alone.
    reproduces_paper: bool = False


# A mean wind along the path (or vertical) the strip-model generator flies in, m/s. Measured on
# fig7_transition_6dof (docs/planning.md): the dash crashes its tip-over in a 0.25 m/s head
# wind at 6 m and holds 0.1 m/s either way; across the path it lands in 1 m/s with Dryden.
PLANE_WIND_TOLERANCE_M_S = 0.1


@dataclasses.dataclass(frozen=True)
class Scenario:
    description: str
    simulation: SimulationSpec
    name: str = ""
    vehicle: VehicleSpec = VehicleSpec()
    initial: InitialSpec = InitialSpec()
    controller: ControllerSpec = ControllerSpec()
    reference: ReferenceSpec = ReferenceSpec()
    record: RecordSpec = RecordSpec()
    model_error: ModelErrorSpec = ModelErrorSpec()
    wind: WindField = WindField()
    sensors: SensorsSpec = SensorsSpec()
    success: SuccessCriteria = SuccessCriteria()
    source: str = ""  # the file it was read from (set by the loader, not a key of the file)

    def __post_init__(self) -> None:
        if not self.description.strip():
            raise FieldError("description", "say which figure this reproduces and with which model")
        if self.controller.kind == "hover" and not self.reference.waypoints:
            raise FieldError("reference.waypoints", "a hover controller needs at least one waypoint")
        if any(self.simulation.wind_ned_m_s) and self.simulation.aero != "full":
            raise FieldError(
                "simulation.wind_ned_m_s", 'wind needs aero = "full" (the hover model has no freestream)'
            )
        if not self.wind.is_still and self.simulation.aero != "full":
            key = "wind.speed_6m_m_s" if self.wind.speed_6m_m_s else "wind.gusts"
            raise FieldError(key, 'wind needs aero = "full" (the hover model has no freestream)')
        if self.wind.turbulence == "dryden" and self.wind.speed_6m_m_s == 0.0:
            raise FieldError(
                "wind.turbulence", "Dryden's intensities scale with wind.speed_6m_m_s: set it > 0"
            )
        if self.wind.turbulence_step_s < self.simulation.timestep_s * (1.0 - 1e-9):
            raise FieldError(
                "wind.turbulence_step_s",
                f"expected at least simulation.timestep_s = {self.simulation.timestep_s:g} s (the plant "
                "meets the air at most once a physics step: a finer turbulence step is computed, never "
                f"felt), got {self.wind.turbulence_step_s:g}",
                related=("simulation.timestep_s",),
            )
        if self.simulation.plant != "mujoco":
            # The point-mass model flies still air on the true state (the paper's Sec. IV).
            if self.controller.state_source == "estimate":
                raise FieldError(
                    "controller.state_source", 'the estimator flies the 6-DOF plant only (plant = "mujoco")'
                )
            if self.sensors.enabled:
                raise FieldError(
                    "sensors.enabled", 'the sensors fly on the 6-DOF plant only (plant = "mujoco")'
                )
            if not self.wind.is_still or any(self.simulation.wind_ned_m_s):
                key = "wind" if not self.wind.is_still else "simulation.wind_ned_m_s"
                raise FieldError(key, 'the point-mass model flies still air (plant = "mujoco" for wind)')
        if self.simulation.plant == "longitudinal" and self.model_error != ModelErrorSpec():
            raise FieldError(
                "model_error", 'the point-mass model flies the vehicle it designs on (plant = "mujoco" only)'
            )
        if self.simulation.plant == "longitudinal" and self.controller.kind != "trajectory":
            raise FieldError("controller.kind", "the longitudinal model flies the trajectory generator only")
        strip = self.controller.kind == "trajectory" and self.controller.trajectory.generator == "strip_model"
        if strip and (self.simulation.plant != "mujoco" or self.simulation.aero != "full"):
            raise FieldError(
                "controller.trajectory.generator",
                '"strip_model" inverts the full-envelope loads; needs simulation.aero = "full" '
                'and plant = "mujoco"',
            )
        if strip:
            self._check_wind_across_the_path()
        planning = (self.controller.planner, self.controller.tracker) != (DEFAULT_PLANNER, DEFAULT_TRACKER)
        if (self.controller.plans_any or planning) and not strip:
            key = "controller.transition" if self.controller.plans_any else "controller.planner"
            raise FieldError(key, 'planned transitions need controller.trajectory.generator = "strip_model"')
        t = self.controller.trajectory
        if self.controller.kind == "trajectory" and not strip:
            nose_up = (t.hover_kp_per_s2, t.hover_kd_per_s) != (None, None) or t.hover_ki_per_s3 != 0.0
            if nose_up or self.controller.transitions != DEFAULT_TRANSITIONS:
                key = "controller.trajectory.hover_*" if nose_up else "controller.transitions"
                raise FieldError(key, 'used by generator = "strip_model" only')
        needs_path = self.controller.kind == "trajectory" or self.simulation.plant == "longitudinal"
        if needs_path and not self.reference.segments:
            raise FieldError("reference.segments", "a trajectory needs at least one path segment")
        if self.reference.segments:
            try:
                self.reference.path()
            except FieldError as error:
                raise FieldError(f"reference.{error.key}", error.message) from None
        if self.reference.waypoints:
            try:
                self.reference.schedule()
            except FieldError as error:
                raise FieldError(f"reference.{error.key}", error.message) from None
        ticks = self.simulation.duration_s * self.controller.rate_hz
        rate = self.controller.rate_hz
        if abs(ticks - round(ticks)) > 1e-6:
            raise FieldError(
                "simulation.duration_s",
                f"must be a whole number of control periods (controller.rate_hz = {rate:g})",
                related=("controller.rate_hz",),
            )
        steps = 1.0 / (self.controller.rate_hz * self.simulation.timestep_s)
        if abs(steps - round(steps)) > 1e-9 * steps or round(steps) < 1:
            raise FieldError(
                "controller.rate_hz",
                f"the control period (1 / {rate:g} Hz) must be a whole number of physics steps "
                f"({steps:.6g} steps of simulation.timestep_s = {self.simulation.timestep_s:g} s)",
                related=("simulation.timestep_s",),
            )
        try:
            self.success.check(self.controller.kind, self.simulation.plant)
        except FieldError as error:
            raise FieldError(
                f"success.{error.key}", error.message, related=("controller.kind", "simulation.plant")
            ) from None
        if self.record.rate_hz is not None:
            ratio = self.controller.rate_hz / self.record.rate_hz
            if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
                raise FieldError(
                    "record.rate_hz",
                    f"must divide the control rate (controller.rate_hz = {rate:g})",
                    related=("controller.rate_hz",),
                )

    def _check_wind_across_the_path(self) -> None:
        """The strip-model generator and the planned transitions invert the loads in the
        path's vertical plane in still air: a mean wind may blow across the path, where that
        plane sees none of it (its turbulence and gusts are flown as disturbances), but along
        the path or vertically at most ``PLANE_WIND_TOLERANCE_M_S``. The component is the
        steady ``simulation.wind_ned_m_s`` plus ``[wind]``'s mean at 6 m."""
        heading = math.radians(self.reference.path_heading_deg)
        c, s = math.cos(heading), math.sin(heading)
        north, east, down = self.simulation.wind_ned_m_s
        steady, vertical = north * c + east * s, abs(down)
        mean_north, mean_east, _ = self.wind.mean_ned_m_s(W20_HEIGHT_M).tolist()
        mean = mean_north * c + mean_east * s
        along = steady + mean
        if abs(along) <= PLANE_WIND_TOLERANCE_M_S and vertical <= PLANE_WIND_TOLERANCE_M_S:
            return
        related: tuple[str, ...]
        if vertical > PLANE_WIND_TOLERANCE_M_S or abs(steady) >= abs(mean):
            key, related = "simulation.wind_ned_m_s", ("reference.path_heading_deg",)
        else:
            key, related = "wind.from_deg", ("wind.speed_6m_m_s", "reference.path_heading_deg")
        raise FieldError(
            key,
            '"strip_model" inverts the loads in still air: a mean wind may blow across the path '
            f"only (along it and vertically at most {PLANE_WIND_TOLERANCE_M_S:g} m/s; got "
            f"{along:.3f} m/s along the path's heading, {self.reference.path_heading_deg:g} deg, "
            f"and {vertical:.3f} m/s vertically)",
            related=related,
        )

    @property
    def uses_sensors(self) -> bool:
        """Sensors sampled (and the estimator run): asked for, or needed by the controller."""
        return self.sensors.enabled or self.controller.state_source == "estimate"

    @property
    def record_every(self) -> int:
        """Control ticks per recorded row."""
        if self.record.rate_hz is None:
            return 1
        return round(self.controller.rate_hz / self.record.rate_hz)

    def vehicle_file(self) -> Path | str:
        """The vehicle's file (relative to the scenario's), or a built-in vehicle's name."""
        base = Path(self.source).parent if self.source else Path.cwd()
        model = self.vehicle.model
        return base / model if model.endswith(".toml") or "/" in model else model

    def vehicle_params(self) -> VehicleParams:
        """The vehicle, with the scenario's overrides applied and validated."""
        try:
            params = load_vehicle(self.vehicle_file())
        except InputError as error:
            if error.source == "vehicle":  # an unknown built-in name: point at the scenario key
                raise InputError(self.source or "scenario", "vehicle.model", error.message) from None
            raise
        if not self.vehicle.overrides:
            return params
        try:
            return with_overrides(params, self.vehicle.overrides.as_dict(), self.source)
        except InputError as error:
            raise InputError(
                self.source or "scenario", f"vehicle.overrides.{error.key}", error.message
            ) from None

    def plant_params(self) -> VehicleParams:
        """The flown vehicle: :meth:`vehicle_params` with ``[model_error.overrides]`` applied."""
        params = self.vehicle_params()
        if not self.model_error.overrides:
            return params
        try:
            return with_overrides(params, self.model_error.overrides.as_dict(), self.source)
        except InputError as error:
            key = f"model_error.overrides.{error.key}"
            raise InputError(self.source or "scenario", key, error.message) from None

    @property
    def plant_reynolds(self) -> float:
        """The flown wing's NACA 0012 table."""
        return self.simulation.reynolds if self.model_error.reynolds is None else self.model_error.reynolds

    def initial_state(self, params: VehicleParams) -> InitialState:
        """The start of the run; random choices drawn from the scenario's seed."""
        i = self.initial
        rng = np.random.default_rng(self.simulation.seed)
        tilt, toward, heading = i.tilt_deg, i.tilt_toward_deg, i.heading_deg
        if i.random_tilt_max_deg > 0.0:
            tilt = float(rng.uniform(0.0, i.random_tilt_max_deg))
            toward = float(rng.uniform(-180.0, 180.0))
        if i.random_heading_max_deg > 0.0:
            heading = float(rng.uniform(-i.random_heading_max_deg, i.random_heading_max_deg))
        # The nose leans toward azimuth `toward`: a rotation about (u x down) for u = that way.
        u = np.array([math.cos(math.radians(toward)), math.sin(math.radians(toward)), 0.0])
        lean = quat.from_rotation_vector(np.cross(u, [0.0, 0.0, 1.0]) * math.radians(tilt))
        attitude = quat.compose(quat.vertical(math.radians(heading)), lean)
        throttle = i.throttle
        if throttle is None:
            throttle = 0.0 if i.on_ground else math.sqrt(params.weight_n / params.max_thrust_n)
        return InitialState(
            position_ned_m=(i.north_m, i.east_m, -i.altitude_m),
            velocity_ned_m_s=i.velocity_ned_m_s,
            attitude=tuple(float(a) for a in attitude),  # type: ignore[arg-type]
            body_rates_rad_s=i.body_rates_rad_s,
            throttle=throttle,
            on_ground=i.on_ground,
        )


def _parse_value(text: str) -> Any:
    """A ``--set`` value: TOML syntax (numbers, booleans, arrays, quoted strings), else a string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def apply_overrides(table: dict[str, Any], overrides: list[str], source: str = "--set") -> dict[str, Any]:
    """A copy of a parsed scenario table with ``key=value`` overrides set at dotted keys."""
    out: dict[str, Any] = copy_table(table)
    for item in overrides:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise InputError(source, item, "expected key=value, e.g. simulation.duration_s=10")
        set_dotted(out, key, _parse_value(text.strip()), source)
    return out


def set_dotted(table: dict[str, Any], key: str, value: Any, source: str) -> None:
    """``table`` with ``value`` at the dotted ``key`` (tables made on the way); a key through
    a value is an :class:`InputError` of ``source``."""
    node = table
    *parents, leaf = key.split(".")
    for part in parents:
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise InputError(source, key, f"{part} is a value, not a table")
        node = child
    node[leaf] = value


def copy_table(value: Any) -> Any:
    """A copy of a parsed TOML table, its nested tables and lists copied too."""
    if isinstance(value, dict):
        return {k: copy_table(v) for k, v in value.items()}
    if isinstance(value, list):
        return [copy_table(v) for v in value]
    return value


def load_scenario(
    path: str | Path,
    overrides: list[str] | None = None,
    seed: int | None = None,
    *,
    given_by: str = "--set",
) -> Scenario:
    """Read and validate a scenario file, with ``--set`` overrides and an optional seed.

    The vehicle (with its overrides) is validated too, so a scenario that loads will run. An
    override or a seed refused is named as ``given_by`` gave it: the CLI's ``--set`` and
    ``--seed`` by default, else (a Python caller, ``load('hover')``) ``given_by: key`` and
    ``given_by: seed``.
    """
    cli = given_by == "--set"
    seed_source, seed_key = ("--seed", None) if cli else (given_by, "seed")
    path = resolve(path)
    table = schema.read_toml(path)
    for reserved in ("source",):
        if reserved in table:
            raise InputError(str(path), reserved, "unknown key")
    if overrides:
        table = apply_overrides(table, overrides, given_by)
    if seed is not None:
        table.setdefault("simulation", {})["seed"] = seed
    table.setdefault("name", path.stem)
    table["source"] = str(path)
    try:
        scenario = schema.build(Scenario, table)
    except FieldError as error:
        key = error.blamed(lambda k: _set_by(overrides, k))
        if _set_by(overrides, key):
            raise InputError(given_by, key, error.message) from None
        if seed is not None and error.key == "simulation.seed":
            raise InputError(seed_source, seed_key, error.message) from None
        line = schema.locate(path.read_text(encoding="utf-8"), error.key)
        raise InputError(str(path), error.key, error.message, line) from None
    try:
        scenario.plant_params()
    except InputError as error:
        if error.key is not None and _set_by(overrides, error.key):
            raise InputError(given_by, error.key, error.message) from None
        raise
    return scenario


def _set_by(overrides: list[str] | None, key: str) -> bool:
    """Whether ``key`` was given by a ``--set`` (itself, or a table holding it)."""
    for item in overrides or ():
        given = item.split("=", 1)[0].strip()
        if key == given or key.startswith(given + "."):
            return True
    return False


def builtin_scenarios() -> list[Path]:
    return sorted(resources.scenarios_dir().glob("*.toml"))


DEFAULT_SCENARIO = "fig4_hover"


def resolve(name_or_path: str | Path) -> Path:
    """A built-in scenario name (``fig4_hover``) or a file path."""
    return resources.builtin_file(name_or_path, resources.scenarios_dir(), "no such built-in scenario")
