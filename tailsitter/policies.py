"""The one registry of controllers: a scenario's ``controller.kind`` -> a policy.

Every kind a scenario may name is a key of :data:`BUILDERS`; an unknown name fails loudly
(the scenario schema also restricts ``kind`` to these names, so a typo in a file is caught
on load). It reads scenarios and wraps policies in the avionics, so it sits above
:mod:`tailsitter.control`, beside :mod:`tailsitter.scenario`: the controllers never import
either (``tests/test_layering.py``).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from tailsitter import quaternion as quat
from tailsitter import schema
from tailsitter.aero import native_strips
from tailsitter.aero.sections import section_curves
from tailsitter.aero.segments import SegmentModel
from tailsitter.avionics import Avionics
from tailsitter.control.attitude import AttitudeGains, AttitudeHold, ControlPower
from tailsitter.control.hover import HoverController, PositionGains, ReferencePace
from tailsitter.control.indi import (
    HoverModelTerms,
    IndiAttitude,
    IndiAttitudeHold,
    IndiAttitudeLoop,
    IndiHoverController,
    IndiRateLoop,
    SegmentModelTerms,
    TermsSource,
)
from tailsitter.control.native_hover import CompiledAttitudeHold, CompiledHover
from tailsitter.control.native_indi import CompiledIndiHover
from tailsitter.control.policy import Policy
from tailsitter.control.trajectory import PointMass, TrajectoryGains
from tailsitter.control.trajectory_policy import LateralGains, TrajectoryController
from tailsitter.errors import FastPathWarning, FieldError
from tailsitter.params import VehicleParams
from tailsitter.planning import Plan, TransitionWindow, cache, plan_path
from tailsitter.planning import pitch_plane as pp
from tailsitter.planning.pitch_plane import PitchPlane
from tailsitter.planning.warm_start import fly_policy
from tailsitter.plant.simulator import Backend
from tailsitter.scenario import AttitudeDesign, Scenario


def segment_model(scenario: Scenario, params: VehicleParams) -> SegmentModel | None:
    """The full-envelope model the controllers design on (None unless ``aero = "full"``),
    evaluated compiled with ``simulation.backend = "native"`` (bit-identical)."""
    sim = scenario.simulation
    if sim.aero != "full":
        return None
    model = SegmentModel.from_vehicle(params, section_curves(sim.sections, reynolds=sim.reynolds))
    return native_strips.accelerated(model) if sim.backend == "native" else model


def control_power(scenario: Scenario, params: VehicleParams) -> ControlPower:
    """What the attitude loop is designed on: the scenario's own aerodynamics at hover."""
    model = segment_model(scenario, params)
    return ControlPower.hover_model(params) if model is None else ControlPower.full_model(params, model)


def attitude_gains(design: AttitudeDesign, params: VehicleParams, power: ControlPower) -> AttitudeGains:
    """The gains a scenario asks for: given directly (their signs checked against the
    plant's, a :class:`FieldError` naming ``controller.attitude.k1[i]``), or by pole placement
    at hover thrust."""
    if design.k1 is not None and design.k2 is not None:
        gains = AttitudeGains(design.k1, design.k2)
        try:
            gains.check_signs(power.effectiveness)
        except FieldError as error:
            raise error.prefixed("controller.attitude") from None
        return gains
    return AttitudeGains.pole_placement(
        params, design.natural_frequency_rad_s, design.damping_ratio, power=power
    )


def terms_source(scenario: Scenario, params: VehicleParams) -> TermsSource:
    """Where the INDI loops take their control effectiveness: the scenario's own aerodynamics
    (the paper's hover model, or the full model scheduled at the measured state)."""
    model = segment_model(scenario, params)
    return HoverModelTerms(params) if model is None else SegmentModelTerms(params, model)


def indi_attitude(scenario: Scenario, params: VehicleParams) -> IndiAttitude:
    """The INDI attitude loop of ``[controller.indi]`` with ``[controller.attitude]``'s poles."""
    c = scenario.controller
    rate_loop = IndiRateLoop(params, terms_source(scenario, params), c.indi, rate_hz=c.rate_hz)
    return IndiAttitude(rate_loop, c.attitude.natural_frequency_rad_s, c.attitude.damping_ratio)


def _hover(scenario: Scenario, params: VehicleParams) -> Policy:
    """Eqs. 25-29; under ``aero = "full"`` with the segment model (moments cancelled, the air
    force fed forward), edge-on translation and the position integral by default. With
    ``controller.inner = "indi"`` the incremental loops of :mod:`tailsitter.control.indi`."""
    c = scenario.controller
    aero = scenario.simulation.aero
    position = PositionGains.pole_placement(
        params.environment.gravity_m_s2,
        c.position.natural_frequency_rad_s,
        c.position.damping_ratio,
        math.radians(c.position.tilt_limit_deg),
        c.position.integral_per_s3(aero),
    )
    power = control_power(scenario, params)
    if c.inner == "indi":
        return IndiHoverController(
            params,
            scenario.reference.schedule(),
            position,
            c.altitude,
            attitude_gains(c.attitude, params, power),
            (c.attitude.natural_frequency_rad_s, c.attitude.damping_ratio),
            terms_source(scenario, params),
            c.indi,
            rate_hz=c.rate_hz,
            power=power,
            aero=segment_model(scenario, params),
            edge_on_speed_m_s=c.position.edge_on_speed(aero),
            heading_rate_rad_s=math.radians(c.position.heading_rate_deg_s),
            pace=ReferencePace(*c.position.pace(aero)),
        )
    return HoverController(
        params,
        scenario.reference.schedule(),
        position,
        c.altitude,
        attitude_gains(c.attitude, params, power),
        rate_hz=c.rate_hz,
        schedule_on_thrust=c.schedule_on_thrust,
        power=power,
        aero=segment_model(scenario, params),
        edge_on_speed_m_s=c.position.edge_on_speed(aero),
        heading_rate_rad_s=math.radians(c.position.heading_rate_deg_s),
        pace=ReferencePace(*c.position.pace(aero)),
    )


def _attitude_hold(scenario: Scenario, params: VehicleParams) -> Policy:
    c = scenario.controller
    throttle = math.sqrt(params.weight_n / params.max_thrust_n)
    desired = quat.vertical(math.radians(scenario.reference.hold_heading_deg))
    if c.inner == "indi":
        return IndiAttitudeHold(indi_attitude(scenario, params), desired, throttle, rate_hz=c.rate_hz)
    power = control_power(scenario, params)
    return AttitudeHold(
        params,
        attitude_gains(c.attitude, params, power),
        desired,
        throttle,
        rate_hz=c.rate_hz,
        schedule_on_thrust=c.schedule_on_thrust,
        power=power,
    )


def trajectory_gains(scenario: Scenario) -> TrajectoryGains:
    """Eq. 42's gains of the scenario (wing-borne ones, for the strip-model generator)."""
    return scenario.controller.trajectory.gains()


def transition_plans(
    scenario: Scenario,
    params: VehicleParams,
    *,
    use_cache: bool = True,
    progress: Callable[[TransitionWindow, str, int, float], None] | None = None,
) -> tuple[Plan, ...]:
    """The scenario's transitions planned on the vehicle it designs on (empty unless
    ``controller.transition`` or ``transition_back`` is ``"planned"``: those directions; only
    those whose window starts within the run's duration), from the cache where they were
    planned before."""
    c = scenario.controller
    model = segment_model(scenario, params)
    if not c.plans_any or model is None:
        return ()
    section = {"sections": scenario.simulation.sections, "reynolds": scenario.simulation.reynolds}
    dashing = dataclasses.replace(
        scenario, controller=dataclasses.replace(c, transition="dash", transition_back="dash")
    )

    def flight(plane: PitchPlane, duration_s: float) -> tuple[NDArray[np.float64], float]:
        """The dashes of today's policy flown on the pitch-plane model: the transitions back's
        starting guess."""
        policy = _trajectory(dashing, params)
        start = plane.steady(0.0, 0.5 * math.pi, 0.5 * math.pi)
        start[pp.THRUST] = start[pp.THRUST_CMD] = 0.0  # standing, the motor off, as on the ground
        return fly_policy(plane, policy, start, duration_s, params.propeller.max_speed_rad_s), policy.rate_hz

    return plan_path(
        params,
        model,
        section,
        scenario.reference.path(),
        c.planner,
        c.tracker,
        1.0 / c.rate_hz,
        use_cache=use_cache,
        progress=progress,
        flight=flight,
        guess=starting_guess_shape(scenario),
        directions=c.planned_directions,
        until_s=scenario.simulation.duration_s,
    )


def starting_guess_shape(scenario: Scenario) -> dict[str, object]:
    """What shapes a transition back's flown starting guess, for the plan's fingerprint: every
    controller key but the planner's, the tracker's and the transitions' choice (the guess is
    the dash whatever they say), and the code of the policy. The inner loop was missing once:
    an INDI run cached its guess's plan under the model loop's key, and the next run of the
    model loop flew it."""
    flown_by = schema.as_table(scenario.controller)
    for key in ("planner", "tracker", "transition", "transition_back"):
        flown_by.pop(key, None)
    return {"policy": "dash", "controller": flown_by, "code": _policy_code_digest()}


def _policy_code_digest() -> str:
    """The source of what flies a transition back's starting guess: the controllers, the
    aerodynamics their designs read, and this module."""
    package = Path(__file__).parent
    files = sorted([*(package / "control").glob("*.py"), *(package / "aero").glob("*.py")])
    return cache.source_digest([*files, Path(__file__)])


def _trajectory(scenario: Scenario, params: VehicleParams) -> Policy:
    c = scenario.controller
    t = c.trajectory
    section = section_curves(scenario.simulation.sections, reynolds=scenario.simulation.reynolds)
    power = control_power(scenario, params)
    attitude = attitude_gains(c.attitude, params, power)
    lateral = LateralGains.pole_placement(
        params.environment.gravity_m_s2,
        t.lateral_natural_frequency_rad_s,
        t.lateral_damping_ratio,
        math.radians(t.bank_limit_deg),
    )
    gains = trajectory_gains(scenario)
    strip = t.generator == "strip_model"
    hover_gains = t.hover_gains() if strip else None
    ki = tuple(fraction * k for fraction, k in zip(t.attitude_integral_per_s, attitude.k1, strict=True))
    policy = TrajectoryController(
        params,
        scenario.reference.path(),
        PointMass.from_vehicle(params, section),
        gains,
        attitude,
        lateral,
        heading_rad=math.radians(scenario.reference.path_heading_deg),
        rate_hz=c.rate_hz,
        attitude_ki=(ki[0], ki[1], ki[2]),
        aero=segment_model(scenario, params) if strip else None,
        hover_gains=hover_gains,
        transitions=c.transitions,
        pitch_rate_limit_rad_s=math.inf if t.pitch_rate_limit_rad_s is None else t.pitch_rate_limit_rad_s,
        power=power,
        plans=transition_plans(scenario, params) if strip else (),
        tracker=c.tracker,
    )
    if c.inner == "indi":
        # INDI behind the model loop's call (TrajectoryController builds its own attitude loop:
        # until it takes one, the loop it flies is swapped here).
        standing = -min(params.wing.trailing_edge_x_m, params.tail.trailing_edge_x_m)
        loop = IndiAttitudeLoop(indi_attitude(scenario, params), standing, t.attitude_integral_per_s)
        policy.attitude = loop  # type: ignore[assignment]
    return policy


BUILDERS: dict[str, Callable[[Scenario, VehicleParams], Policy]] = {
    "hover": _hover,
    "attitude_hold": _attitude_hold,
    "trajectory": _trajectory,
}


def _compiled(policy: Policy, scenario: Scenario) -> Policy:
    """The paper's hover controller, or its attitude loop alone, or the INDI hover on the truth,
    compiled, bit-identical (tailsitter.control.native_hover, native_indi), where it can be; a
    configuration the twins do not cover flies ``policy``, said in one
    :class:`~tailsitter.errors.FastPathWarning`. The other controllers have no compiled twin:
    ``policy``."""
    try:
        if isinstance(policy, IndiHoverController):
            if policy.aero is None and scenario.controller.state_source == "truth":
                return CompiledIndiHover.from_controller(policy)
            return policy  # the full model's, or on the estimate: the Python twin has no other
        if isinstance(policy, HoverController) and policy.aero is None:
            return CompiledHover.from_controller(policy)
        if isinstance(policy, AttitudeHold):
            return CompiledAttitudeHold(policy)
    except ValueError as error:
        warnings.warn(
            f"{scenario.name}: {error}; the Python controller and loop fly instead "
            "(the same flight bit for bit, several times slower)",
            FastPathWarning,
            stacklevel=1,  # shown once a process: every copy of a batch would say the same
        )
    return policy


def controller_backend(policy: Policy) -> Backend:
    """What computes ``policy``'s commands (behind the avionics, its controller's): "native"
    for a compiled twin, else "python"."""
    inner = policy.inner if isinstance(policy, Avionics) else policy
    return (
        "native" if isinstance(inner, CompiledHover | CompiledAttitudeHold | CompiledIndiHover) else "python"
    )


def build_policy(scenario: Scenario, params: VehicleParams) -> Policy:
    """The scenario's controller, behind the avionics (sensors and estimator) when the
    scenario uses sensors (:mod:`tailsitter.avionics`); with ``simulation.backend = "native"``
    the paper's hover controller compiled (:class:`~tailsitter.control.native_hover.CompiledHover`,
    the same commands bit for bit) where it can be."""
    kind = scenario.controller.kind
    try:
        builder = BUILDERS[kind]
    except KeyError:
        raise KeyError(f"unknown controller kind {kind!r}; known: {', '.join(sorted(BUILDERS))}") from None
    policy = builder(scenario, params)
    if scenario.simulation.backend == "native":
        policy = _compiled(policy, scenario)
    if not scenario.uses_sensors:
        return policy
    if params.sensors is None:
        raise FieldError("sensors.enabled", f"the vehicle {params.name!r} has no [sensors] tables")
    try:
        params.sensors.check_rates(policy.rate_hz)
    except FieldError as error:
        raise FieldError(f"sensors.enabled (vehicle sensors.{error.key})", error.message) from None
    return Avionics(
        policy,
        params.sensors,
        seed=scenario.simulation.seed,
        gravity_m_s2=params.environment.gravity_m_s2,
        state_source=scenario.controller.state_source,
    )
