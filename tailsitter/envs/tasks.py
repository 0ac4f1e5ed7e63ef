"""The tasks: what an episode starts from, what it observes, what it rewards, when it ends.

Common to every task (:class:`PogoTask`):

- **Start.** The scenario's own start (:meth:`~tailsitter.scenario.Scenario.initial_state`:
  the ``initial`` table's position, velocity, body rates, heading, throttle, by default hover
  throttle, aloft) plus offsets drawn from the task's own ``RandomState``
  (:attr:`PogoTask.random`), each uniform: position per axis in ``+-max_offset_m``, velocity
  per axis in ``+-max_speed_m_s``, a tilt of the nose off the vertical in
  ``[0, max_tilt_deg]`` toward any azimuth (in place of ``initial.tilt_deg``, as the
  scenario's own ``random_tilt_max_deg`` would be; :func:`~tailsitter.envs.load` refuses a
  fixed tilt that a random one would replace), the belly's heading ``+-max_heading_deg`` off
  ``initial.heading_deg``; the surfaces at zero. The draws come in that order, then the
  episode's sensor seed and its wind seed (the turbulence's realisation,
  :meth:`tailsitter.wind.WindSampler.reset`), whatever the options, so that one seed gives
  the same starts with and without sensors or wind. An ``initial`` value the start would not
  honour is refused by the loader in one line naming its key (:meth:`PogoTask.check_initial`).
- **Observation** (an ``OrderedDict`` of float64 arrays): ``attitude`` (the paper's
  scalar-last quaternion of the body in NED, with eta4 >= 0), ``body_velocity_m_s`` (u, v,
  w), ``body_rates_rad_s`` (p, q, r), ``surfaces_rad`` (left elevon, right elevon, rudder,
  as the servos have them), ``throttle`` (the propeller's speed over its maximum, after the
  motor lag), then the task's errors to its target (below; vectors in body axes, target less
  vehicle), then ``last_action`` (zeros at an episode's start), then with ``sensors=True`` the
  readings of :mod:`tailsitter.envs.sensing`.
- **Reward**, each tick, in [0, 1]: products of dm_control's ``rewards.tolerance`` terms
  (gaussian, 0.1 at the margin past the bound), so a return is comparable with the number of
  ticks.
- **Termination.** Discount 0, ending the episode: the simulator's divergence
  (:class:`~tailsitter.plant.simulator.DivergenceError`), the runner's safety monitor
  (:class:`~tailsitter.safety.SafetyMonitor`: a crash, a hard touchdown, a runaway state), or
  leaving the arena (farther than ``arena_m`` from the task's arena centre). Discount 1: the
  time limit, ``simulation.duration_s`` of the scenario in control ticks (counted here, so
  that a crash on the last tick is still a crash). :attr:`PogoTask.end` says which.
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict
from typing import Any, ClassVar

import numpy as np
from dm_control.rl import control
from dm_control.utils import rewards
from dm_env import specs
from numpy.typing import NDArray

from tailsitter import quaternion as quat
from tailsitter import seeding
from tailsitter.control.attitude import error_quaternion
from tailsitter.envs.actions import ActionMap
from tailsitter.envs.physics import PogoPhysics
from tailsitter.envs.sensing import SENSOR_SIZES, SensorReadings
from tailsitter.errors import FieldError
from tailsitter.paths import path_from_tables
from tailsitter.scenario import Scenario
from tailsitter.state import InitialState, VehicleState

Array = NDArray[np.float64]

COMMON_OBSERVATIONS: tuple[tuple[str, int], ...] = (
    ("attitude", 4),
    ("body_velocity_m_s", 3),
    ("body_rates_rad_s", 3),
    ("surfaces_rad", 3),
    ("throttle", 1),
)
ACTION_SIZE = 4

# The transition task's path (z up, along the path's heading): a short climb, the Fig. 7
# transition to a 10 m/s cruise, 60 m of it, the Fig. 7 pull-up and transition back, a hover.
TRANSITION_PATH: tuple[tuple[tuple[str, str | float], ...], ...] = (
    (("kind", "climb"), ("rate_m_s", 1.0), ("height_m", 3.0), ("ramp_s", 2.0)),
    (("kind", "transition"), ("speed_m_s", 10.0), ("duration_s", 16.0)),
    (("kind", "level"), ("speed_m_s", 10.0), ("distance_m", 60.0), ("ramp_s", 0.0)),
    (("kind", "pull_up"), ("climb_rate_m_s", 1.5), ("duration_s", 4.0)),
    (("kind", "transition_back"), ("duration_s", 10.0)),
    (("kind", "hover"), ("duration_s", 5.0), ("ramp_s", 4.0)),
)


def _inline(pairs: tuple[tuple[str, str | float], ...]) -> str:
    """A TOML inline table of a path segment."""
    items = (f'{k} = "{v}"' if isinstance(v, str) else f"{k} = {v!r}" for k, v in pairs)
    return "{" + ", ".join(items) + "}"


def episode_random(task: str, seed: int) -> np.random.RandomState:
    """The task's RandomState for ``seed``: drawing from ``seeding.stream(seed, "envs.<task>")``."""
    return np.random.RandomState(seeding.stream(seed, f"envs.{task}").bit_generator)


@dataclasses.dataclass(frozen=True)
class Offsets:
    """The bounds of the start's random offsets from the task's centre (module docstring)."""

    max_offset_m: float = 0.0
    max_speed_m_s: float = 0.0
    max_tilt_deg: float = 0.0
    max_heading_deg: float = 0.0

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{field.name} must be finite and >= 0, got {value}")
        if self.max_tilt_deg > 180.0 or self.max_heading_deg > 180.0:
            raise ValueError("max_tilt_deg and max_heading_deg must be at most 180")


def _tolerance(x: float, bound: float, margin: float) -> float:
    """1 within ``bound``, gaussian to 0.1 at ``margin`` beyond it (dm_control's shaping)."""
    return float(rewards.tolerance(x, bounds=(0.0, bound), margin=margin))


@dataclasses.dataclass(frozen=True)
class Target:
    """Where the vehicle should be at one time: NED position (m) and velocity (m/s), and the
    attitude to hold (None: the task has none)."""

    position_ned_m: Array
    velocity_ned_m_s: Array
    attitude: Array | None = None


@dataclasses.dataclass(frozen=True)
class Errors:
    """One state against the target, worked out once per state (observation, reward and
    termination read it): NED errors (target less vehicle), Eq. 26's attitude error (eta4 >= 0,
    None without a target attitude) and the body axes (the attitude matrix, NED -> body)."""

    position_ned_m: Array
    velocity_ned_m_s: Array
    attitude: Array | None
    ned_to_body: Array

    @property
    def distance_m(self) -> float:
        return float(np.linalg.norm(self.position_ned_m))

    @property
    def attitude_angle_rad(self) -> float:
        """The rotation angle of the attitude error (0 without a target attitude), rad."""
        return 0.0 if self.attitude is None else _angle(self.attitude)

    def body(self, ned: Array) -> Array:
        out: Array = self.ned_to_body @ ned
        return out


def _angle(error: Array) -> float:
    """The rotation angle of an error quaternion (eta4 >= 0), rad."""
    return 2.0 * math.atan2(float(np.linalg.norm(error[:3])), float(error[3]))


class PogoTask(control.Task):  # type: ignore[misc]  # dm_control is untyped
    """What the tasks share (module docstring); a task says its centre, target and reward."""

    name: ClassVar[str]
    # The task's own observations (name, size), between the common ones and last_action.
    TASK_OBSERVATIONS: ClassVar[tuple[tuple[str, int], ...]]
    BASE_SCENARIO: ClassVar[str]  # the built-in scenario the task starts from
    DEFAULT_AERO: ClassVar[str]
    DEFAULT_ARENA_M: ClassVar[float]

    @classmethod
    def scenario_overrides(cls, aero: str) -> list[str]:
        """``--set`` overrides that make :attr:`BASE_SCENARIO` this task's (before the user's)."""
        return [f'simulation.aero="{aero}"']

    @classmethod
    def default_offsets(cls, scenario: Scenario) -> Offsets:
        raise NotImplementedError

    def __init__(
        self,
        scenario: Scenario,
        actions: ActionMap,
        *,
        random: np.random.RandomState,
        offsets: Offsets,
        arena_m: float,
        sensors: bool = False,
    ):
        if not arena_m > 0.0:
            raise ValueError(f"arena_m must be positive, got {arena_m}")
        self.scenario = scenario
        self.plant = scenario.plant_params()
        self.actions = actions
        self.offsets = offsets
        self.arena_m = arena_m
        self._random = random
        self.rate_hz = scenario.controller.rate_hz
        # Whole by the scenario's validation (duration_s is a whole number of control periods).
        self.episode_ticks = round(scenario.simulation.duration_s * self.rate_hz)
        self._sensors: SensorReadings | None = None
        if sensors:
            if self.plant.sensors is None:
                raise ValueError(f"sensors=True: the vehicle {self.plant.name!r} has no [sensors] tables")
            try:  # as build_policy checks them for a run
                self.plant.sensors.check_rates(self.rate_hz)
            except FieldError as error:
                message = f"sensors=True: the vehicle's sensors.{error.key} {error.message}"
                raise FieldError("controller.rate_hz", message) from None
            self._sensors = SensorReadings(
                self.plant.sensors, self.rate_hz, self.plant.environment.gravity_m_s2
            )
        self.check_initial(scenario, offsets)
        self._max_speed = self.plant.propeller.max_speed_rad_s
        self._ticks = 0
        self._last_action = np.zeros(ACTION_SIZE)
        self.initial: InitialState | None = None  # the start of the present episode
        self.end: str | None = None  # why the last episode ended ("crashed", ..., "time limit")
        self._errors: tuple[VehicleState, Errors] | None = None

    # The parts a task defines.

    # Whether the task reads initial.random_tilt_max_deg and random_heading_max_deg (as the
    # defaults of its tilt and heading offsets); a task that does not refuses them.
    READS_RANDOM_BOUNDS: ClassVar[bool] = False

    def check_initial(self, scenario: Scenario, offsets: Offsets) -> None:
        """Refuse, naming the key (:class:`~tailsitter.errors.FieldError`), an ``initial``
        value the start would not honour: on the ground (the tasks start aloft), a fixed tilt
        the random one replaces, random bounds the task does not read (its options say them),
        or a start within 1 m of the ground once offset."""
        i = scenario.initial
        if i.on_ground:
            raise FieldError("initial.on_ground", f"the {self.name} task starts aloft: leave it false")
        if offsets.max_tilt_deg > 0.0:
            for key in ("tilt_deg", "tilt_toward_deg"):
                if getattr(i, key) != 0.0:
                    raise FieldError(
                        f"initial.{key}",
                        f"the start's tilt is drawn (max_tilt_deg = {offsets.max_tilt_deg:g}); "
                        "pass max_tilt_deg=0 to start at a fixed tilt",
                    )
        if not self.READS_RANDOM_BOUNDS:
            for key, option in (
                ("random_tilt_max_deg", "max_tilt_deg"),
                ("random_heading_max_deg", "max_heading_deg"),
            ):
                if getattr(i, key) != 0.0:
                    raise FieldError(
                        f"initial.{key}", f"the {self.name} task's bound is the {option} option: pass that"
                    )
        lowest = i.altitude_m - offsets.max_offset_m
        if lowest < 1.0:
            raise ValueError(
                f"the start could be {lowest:.2f} m up (initial.altitude_m less max_offset_m): "
                "keep it at least 1 m above the ground"
            )

    def anchor(self, state: VehicleState) -> None:
        """The episode's first state, before anything is observed: a task whose target moves
        with the start sets it here (the transition's path); by default nothing."""

    def target(self, time_s: float) -> Target:
        """Where the vehicle should be at ``time_s``; the arena is centred there too."""
        raise NotImplementedError

    def task_observations(self, state: VehicleState, errors: Errors) -> OrderedDict[str, Array]:
        """The errors to the target: position and velocity, body axes, target less vehicle
        (and the attitude error, where the task has a target attitude)."""
        obs = OrderedDict(
            [
                ("position_error_body_m", errors.body(errors.position_ned_m)),
                ("velocity_error_body_m_s", errors.body(errors.velocity_ned_m_s)),
            ]
        )
        if errors.attitude is not None:
            obs["attitude_error"] = errors.attitude.copy()
        return obs

    def reward(self, state: VehicleState, errors: Errors) -> float:
        raise NotImplementedError

    def errors(self, state: VehicleState) -> Errors:
        """``state`` against :meth:`target` (cached for the last state asked about)."""
        cached = self._errors
        if cached is not None and cached[0] is state:
            return cached[1]
        target = self.target(state.time_s)
        attitude = None if target.attitude is None else error_quaternion(state.attitude, target.attitude)
        errors = Errors(
            target.position_ned_m - state.position_ned_m,
            target.velocity_ned_m_s - state.velocity_ned_m_s,
            attitude,
            quat.attitude_matrix(state.attitude),
        )
        self._errors = (state, errors)
        return errors

    # The dm_control Task.

    @property
    def random(self) -> np.random.RandomState:
        """The task's RandomState: every draw of every episode comes from it."""
        return self._random

    def reseed(self, seed: int) -> None:
        """Draw the next episodes from ``seed``'s stream, as a new environment would."""
        self._random = episode_random(self.name, seed)

    def draw_initial(self) -> InitialState:
        """The start of an episode: the scenario's, offset (module docstring)."""
        r, o, i = self._random, self.offsets, self.scenario.initial
        north, east, down = r.uniform(-o.max_offset_m, o.max_offset_m, 3).tolist()
        vn, ve, vd = (np.array(i.velocity_ned_m_s) + r.uniform(-o.max_speed_m_s, o.max_speed_m_s, 3)).tolist()
        tilt = float(r.uniform(0.0, o.max_tilt_deg))
        toward = float(r.uniform(-180.0, 180.0))
        heading = float(r.uniform(-o.max_heading_deg, o.max_heading_deg))
        # The scenario's own construction of a start (Scenario.initial_state), its random
        # draws off: the task has drawn them, from its own stream.
        start = dataclasses.replace(
            i,
            north_m=i.north_m + north,
            east_m=i.east_m + east,
            altitude_m=i.altitude_m - down,
            velocity_ned_m_s=(vn, ve, vd),
            heading_deg=i.heading_deg + heading,
            tilt_deg=tilt if o.max_tilt_deg > 0.0 else i.tilt_deg,
            tilt_toward_deg=toward if o.max_tilt_deg > 0.0 else i.tilt_toward_deg,
            random_tilt_max_deg=0.0,
            random_heading_max_deg=0.0,
        )
        return dataclasses.replace(self.scenario, initial=start).initial_state(self.plant)

    def initialize_episode(self, physics: PogoPhysics) -> None:
        self.initial = self.draw_initial()
        sensor_seed = int(self._random.randint(0, 2**31 - 1))
        wind_seed = int(self._random.randint(0, 2**31 - 1))
        state = physics.start(self.initial, wind_seed=wind_seed)
        self._errors = None
        self.anchor(state)
        self.actions.reset(state)
        self._ticks = 0
        self._last_action = np.zeros(ACTION_SIZE)
        self.end = None
        if self._sensors is not None:
            self._sensors.start(sensor_seed, state)

    def before_step(self, action: Any, physics: PogoPhysics) -> None:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (ACTION_SIZE,):
            raise ValueError(f"expected an action of shape ({ACTION_SIZE},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ValueError(f"non-finite action {a}")
        a = np.clip(a, -1.0, 1.0)
        self._last_action = a
        physics.set_control(self.actions.command(a, physics.state()))

    def after_step(self, physics: PogoPhysics) -> None:
        self._ticks += 1
        if self._sensors is not None:
            self._sensors.sample(physics.state())

    def get_observation(self, physics: PogoPhysics) -> OrderedDict[str, Array]:
        s = physics.state()
        errors = self.errors(s)
        obs: OrderedDict[str, Array] = OrderedDict(
            [
                ("attitude", quat.shortest(s.attitude)),
                ("body_velocity_m_s", s.body_velocity_m_s),
                ("body_rates_rad_s", s.body_rates_rad_s.copy()),
                ("surfaces_rad", np.array([s.elevon_left_rad, s.elevon_right_rad, s.rudder_rad])),
                ("throttle", np.array([s.propeller_speed_rad_s / self._max_speed])),
            ]
        )
        obs.update(self.task_observations(s, errors))
        obs["last_action"] = self._last_action.copy()
        if self._sensors is not None:
            obs.update(self._sensors.observations())
        return obs

    def observation_spec(self, physics: PogoPhysics) -> OrderedDict[str, Any]:
        sizes = [*COMMON_OBSERVATIONS, *self.TASK_OBSERVATIONS, ("last_action", ACTION_SIZE)]
        if self._sensors is not None:
            sizes += SENSOR_SIZES
        return OrderedDict((name, specs.Array((n,), np.float64, name=name)) for name, n in sizes)

    def action_spec(self, physics: PogoPhysics) -> Any:
        """Every element in [-1, 1]; the bounds arrays of the action's shape, as dm_control's
        own tasks give them (a scalar bound broadcasts, but ``minimum.shape`` then says ())."""
        return specs.BoundedArray(
            (ACTION_SIZE,),
            np.float64,
            np.full(ACTION_SIZE, -1.0),
            np.full(ACTION_SIZE, 1.0),
            name="action",
        )

    def get_reward(self, physics: PogoPhysics) -> float:
        state = physics.state()
        return self.reward(state, self.errors(state))

    def get_termination(self, physics: PogoPhysics) -> float | None:
        """0 on a crash, divergence or leaving the arena; 1 at the time limit; else None."""
        if physics.ended is not None:
            self.end = physics.ended.status
            return 0.0
        if self.errors(physics.state()).distance_m > self.arena_m:
            self.end = "left the arena"
            return 0.0
        if self._ticks >= self.episode_ticks:
            self.end = "time limit"
            return 1.0
        return None


class Hover(PogoTask):
    """Reach and hold a waypoint: the scenario's waypoint schedule (by default one waypoint,
    10 m up over the origin, belly north), from a start offset from the scenario's ``initial``
    one (by default on that waypoint; move ``initial`` with the waypoint to keep it there).

    Observations: ``position_error_body_m``, ``velocity_error_body_m_s`` (to the schedule's
    reference, body axes, target less vehicle) and ``attitude_error`` (Eq. 26's error
    quaternion to upright at the reference's heading, eta4 >= 0).

    Reward: ``P * (0.5 + 0.5 A)``, P = 1 within 0.2 m of the reference (0.1 at 2.2 m), A = 1
    within 10 deg of upright at its heading (0.1 at 100 deg): holding the waypoint earns at
    least half, holding it upright and on heading all. Arena: ``arena_m`` (20 m) from the
    reference.
    """

    name = "hover"
    TASK_OBSERVATIONS = (("position_error_body_m", 3), ("velocity_error_body_m_s", 3), ("attitude_error", 4))
    BASE_SCENARIO = "fig4_hover"
    DEFAULT_AERO = "hover"
    DEFAULT_ARENA_M = 20.0

    @classmethod
    def scenario_overrides(cls, aero: str) -> list[str]:
        return [
            *super().scenario_overrides(aero),
            "simulation.duration_s=10.0",
            "initial.on_ground=false",
            "initial.altitude_m=10.0",
            "reference.waypoints=[{time_s = 0.0, north_m = 0.0, east_m = 0.0, altitude_m = 10.0}]",
        ]

    @classmethod
    def default_offsets(cls, scenario: Scenario) -> Offsets:
        return Offsets(max_offset_m=2.0, max_speed_m_s=0.5, max_tilt_deg=10.0, max_heading_deg=30.0)

    def __init__(self, scenario: Scenario, actions: ActionMap, **kwargs: Any):
        self.schedule = scenario.reference.schedule()
        self._upright = (0.0, quat.vertical(0.0))
        super().__init__(scenario, actions, **kwargs)

    def target(self, time_s: float) -> Target:
        ref = self.schedule.reference(time_s)
        if ref.heading_rad != self._upright[0]:  # eta_v at the heading, kept while it holds
            self._upright = (ref.heading_rad, quat.vertical(ref.heading_rad))
        return Target(ref.position_ned_m, ref.velocity_ned_m_s, self._upright[1])

    def reward(self, state: VehicleState, errors: Errors) -> float:
        on_spot = _tolerance(errors.distance_m, 0.2, 2.0)
        upright = _tolerance(errors.attitude_angle_rad, math.radians(10.0), math.pi / 2)
        return on_spot * (0.5 + 0.5 * upright)


class AttitudeRecovery(PogoTask):
    """Recover upright from a tumble: the ``attitude_recovery`` scenario's start (50 m up, at
    hover throttle, tilted up to ``initial.random_tilt_max_deg`` = 90 deg toward any azimuth,
    the heading up to ``initial.random_heading_max_deg`` = 180 deg off), to be brought to and
    held at eta_v turned to ``reference.hold_heading_deg``.

    Observations: ``position_error_body_m``, ``velocity_error_body_m_s`` (to the ``initial`` point,
    at rest) and ``attitude_error`` (Eq. 26's error quaternion to the held attitude).

    Reward: ``U * (0.5 + 0.5 S)``, U = 1 within 5 deg of the held attitude (the run summary's
    recovery criterion; 0.1 at 95 deg), S = 1 below 0.5 rad/s of body rate (0.1 at 5.5 rad/s):
    upright earns at least half, upright and still all. Arena: ``arena_m`` (30 m) from the
    ``initial`` point; the ground, 50 m below, is the safety monitor's.
    """

    name = "attitude_recovery"
    READS_RANDOM_BOUNDS = True
    TASK_OBSERVATIONS = (("position_error_body_m", 3), ("velocity_error_body_m_s", 3), ("attitude_error", 4))
    BASE_SCENARIO = "attitude_recovery"
    DEFAULT_AERO = "hover"
    DEFAULT_ARENA_M = 30.0

    @classmethod
    def default_offsets(cls, scenario: Scenario) -> Offsets:
        """No offset in position or speed; the scenario's random tilt and heading bounds."""
        i = scenario.initial
        return Offsets(max_tilt_deg=i.random_tilt_max_deg, max_heading_deg=i.random_heading_max_deg)

    def __init__(self, scenario: Scenario, actions: ActionMap, **kwargs: Any):
        super().__init__(scenario, actions, **kwargs)
        i = scenario.initial
        self._start = np.array([i.north_m, i.east_m, -i.altitude_m])
        self.held = quat.vertical(math.radians(scenario.reference.hold_heading_deg))

    def target(self, time_s: float) -> Target:
        return Target(self._start, np.zeros(3), self.held)

    def reward(self, state: VehicleState, errors: Errors) -> float:
        upright = _tolerance(errors.attitude_angle_rad, math.radians(5.0), math.pi / 2)
        still = _tolerance(float(np.linalg.norm(state.body_rates_rad_s)), 0.5, 5.0)
        return upright * (0.5 + 0.5 * still)


class Transition(PogoTask):
    """Follow a timed hover-to-cruise-to-hover path: the scenario's ``reference.segments``
    (by default a climb, the Fig. 7 transition to 10 m/s, a short cruise, the pull-up, the
    transition back and a hover), its vertical plane along ``reference.path_heading_deg``
    from the episode's start: the path is anchored where the vehicle starts (the scenario's
    ``initial`` position, 20 m up, plus the episode's offset), as the built-in trajectory
    policy anchors it where its first tick finds the vehicle, so that the baseline flies the
    path the task scores. The start's belly heading is ``initial.heading_deg`` (0, as the
    default path's): give it with another ``path_heading_deg``, as for ``tailsitter run``.

    Only meaningful with ``aero = "full"``: the paper's hover model (``aero = "hover"``) has
    no freestream forces, so no wing lift; there the path can only be flown on the thrust,
    nose tipped like a multirotor's (the task builds and runs, and rewards the same).

    Observations: ``position_error_body_m``, ``velocity_error_body_m_s`` (to the path, body
    axes, path less vehicle) and ``path_progress`` (time over the path's duration: the path
    is timed; clipped to [0, 1]: 1 from the path's end on, since the episode is its duration
    rounded up to whole seconds).

    Reward: ``P * (0.5 + 0.5 V)``, P = 1 within 1 m of the path (0.1 at 11 m), V = 1 within
    1 m/s of its velocity (0.1 at 6 m/s). Arena: ``arena_m`` (30 m) from the path's point
    now (the corridor's dashes leave the path by design, up to about 10 m in the zoom).
    """

    name = "transition"
    TASK_OBSERVATIONS = (("position_error_body_m", 3), ("velocity_error_body_m_s", 3), ("path_progress", 1))
    BASE_SCENARIO = "fig7_transition_6dof"
    DEFAULT_AERO = "full"
    DEFAULT_ARENA_M = 30.0

    @classmethod
    def scenario_overrides(cls, aero: str) -> list[str]:
        """Aloft at 20 m on :data:`TRANSITION_PATH`, the time limit its duration, the scenario's
        policy (the controller agent's) dashing across the corridor's gaps (the built-in
        scenario plans its transitions: a plan per path takes minutes, ``--set
        'controller.transition="planned"'`` asks for it); with the hover model the paper's
        point-mass generator (the strip model inverts the full loads)."""
        path = path_from_tables([dict(segment) for segment in TRANSITION_PATH])
        seconds = math.ceil(path.duration_s - 1e-9)  # whole seconds: whole ticks at any integer rate
        segments = ", ".join(_inline(segment) for segment in TRANSITION_PATH)
        out = [
            *super().scenario_overrides(aero),
            f"simulation.duration_s={float(seconds)!r}",
            "initial.on_ground=false",
            "initial.altitude_m=20.0",
            f"reference.segments=[{segments}]",
            'controller.transition="dash"',
        ]
        if aero != "full":
            out.append('controller.trajectory={generator = "point_mass", kp_per_s2 = 1.44, kd_per_s = 2.4}')
        return out

    @classmethod
    def default_offsets(cls, scenario: Scenario) -> Offsets:
        return Offsets(max_offset_m=0.5, max_tilt_deg=3.0, max_heading_deg=5.0)

    def __init__(self, scenario: Scenario, actions: ActionMap, **kwargs: Any):
        super().__init__(scenario, actions, **kwargs)
        i = scenario.initial
        self.path = scenario.reference.path()
        # The path's start, NED, m: the nominal start until an episode anchors it (anchor).
        self.origin = np.array([i.north_m, i.east_m, -i.altitude_m])
        h = math.radians(scenario.reference.path_heading_deg)
        self._along = np.array([math.cos(h), math.sin(h), 0.0])

    def anchor(self, state: VehicleState) -> None:
        """The path starts where the episode does (the class docstring)."""
        self.origin = state.position_ned_m.copy()

    def target(self, time_s: float) -> Target:
        p = self.path.sample(time_s)
        (x, z), (vx, vz) = p.position_m, p.velocity_m_s
        up = np.array([0.0, 0.0, -1.0])
        return Target(self.origin + x * self._along + z * up, vx * self._along + vz * up)

    def task_observations(self, state: VehicleState, errors: Errors) -> OrderedDict[str, Array]:
        obs = super().task_observations(state, errors)
        obs["path_progress"] = np.array([min(max(state.time_s / self.path.duration_s, 0.0), 1.0)])
        return obs

    def reward(self, state: VehicleState, errors: Errors) -> float:
        on_path = _tolerance(errors.distance_m, 1.0, 10.0)
        pace = _tolerance(float(np.linalg.norm(errors.velocity_ned_m_s)), 1.0, 5.0)
        return on_path * (0.5 + 0.5 * pace)
