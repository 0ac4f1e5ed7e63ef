"""Scenario files: the built-ins, validation of every kind of bad input, --set, seeds, pickling."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

from tailsitter import InputError, VehicleParams
from tailsitter import quaternion as quat
from tailsitter.control.trajectory_policy import TrajectoryController
from tailsitter.policies import build_policy
from tailsitter.runner import check_flight
from tailsitter.scenario import builtin_scenarios, load_scenario, resolve

FIG4 = next(p for p in builtin_scenarios() if p.stem == "fig4_hover")


def test_builtin_scenarios_load_and_say_what_they_reproduce() -> None:
    paths = builtin_scenarios()
    assert {p.stem for p in paths} >= {"fig4_hover", "attitude_recovery"}
    for path in paths:
        scenario = load_scenario(path)
        assert scenario.name == path.stem
        text = scenario.description
        assert "Fig" in text or "figure" in text
        assert "MuJoCo" in text or "longitudinal" in text


def _edited(tmp_path: Path, old: str, new: str, source: Path = FIG4) -> Path:
    text = source.read_text()
    assert old in text
    path = tmp_path / "scenario.toml"
    path.write_text(text.replace(old, new, 1))
    return path


@pytest.mark.parametrize(
    ("old", "new", "key", "fragment"),
    [
        ("duration_s = 45.0", "duration_s = 45.0\nduraton_s = 10.0", "simulation.duraton_s", "unknown key"),
        ("duration_s = 45.0", "duration_s = -1.0", "simulation.duration_s", "expected a number > 0"),
        ("duration_s = 45.0", 'duration_s = "long"', "simulation.duration_s", "expected a number"),
        ('aero = "hover"', 'aero = "magic"', "simulation.aero", "expected one of 'hover', 'full', 'none'"),
        ('kind = "hover"', 'kind = "pid"', "controller.kind", "expected one of"),
        ("tilt_limit_deg = 20.0", "tilt_limit_deg = 95.0", "controller.position.tilt_limit_deg", "< 90"),
        ("rate_hz = 100.0", "rate_hz = 300.0", "controller.rate_hz", "whole number of physics steps"),
        (
            "duration_s = 45.0",
            "duration_s = 45.005",
            "simulation.duration_s",
            "whole number of control periods",
        ),
        ("time_s = 6.0", "time_s = 0.5", "reference.waypoints[2].time_s", "must increase strictly"),
        ('model = "pogo"', 'model = "gogo"', "vehicle.model", "unknown built-in vehicle 'gogo'"),
    ],
)
def test_bad_values_name_the_file_the_key_and_the_line(
    tmp_path: Path, old: str, new: str, key: str, fragment: str
) -> None:
    path = _edited(tmp_path, old, new)
    with pytest.raises(InputError) as caught:
        load_scenario(path)
    error = caught.value
    assert (error.source, error.key) == (str(path), key)
    assert fragment in error.message
    assert "\n" not in str(error)
    if error.line is not None:  # where TOML has the key on a line, that line holds it
        line = path.read_text().splitlines()[error.line - 1]
        leaf = key.split(".")[-1].split("[")[0]
        assert leaf in line or line.startswith("[")


def test_vehicle_overrides_are_validated_against_the_vehicle_schema(tmp_path: Path) -> None:
    path = _edited(tmp_path, 'model = "pogo"', 'model = "pogo"\n[vehicle.overrides.mass]\nmass_kg = 0.4')
    assert load_scenario(path).vehicle_params().mass.mass_kg == 0.4
    bad = _edited(tmp_path, 'model = "pogo"', 'model = "pogo"\n[vehicle.overrides.mass]\nmass_kg = -1')
    with pytest.raises(InputError, match=r"vehicle\.overrides\.mass\.mass_kg: expected a number > 0"):
        load_scenario(bad)
    unknown = _edited(tmp_path, 'model = "pogo"', 'model = "pogo"\n[vehicle.overrides.mass]\nweight = 1')
    with pytest.raises(InputError, match=r"vehicle\.overrides\.mass\.weight: unknown vehicle parameter"):
        load_scenario(unknown)


def test_syntax_error_missing_file_and_unknown_name(tmp_path: Path) -> None:
    path = _edited(tmp_path, "duration_s = 45.0", "duration_s = = 45.0")
    with pytest.raises(InputError, match="TOML syntax error") as caught:
        load_scenario(path)
    assert caught.value.line is not None
    assert "= =" in path.read_text().splitlines()[caught.value.line - 1]
    with pytest.raises(InputError, match="no such file"):
        load_scenario(tmp_path / "nothing.toml")
    with pytest.raises(InputError, match="no such built-in scenario"):
        load_scenario("fig99")
    missing = tmp_path / "short.toml"
    missing.write_text('description = "Fig. none, MuJoCo"\n')
    with pytest.raises(InputError, match=r"simulation: missing; expected a table"):
        load_scenario(missing)


def test_set_overrides_apply_with_the_same_validation() -> None:
    scenario = load_scenario(FIG4, ["simulation.duration_s=20", "controller.position.tilt_limit_deg=15"])
    assert scenario.simulation.duration_s == 20.0
    assert scenario.controller.position.tilt_limit_deg == 15.0
    assert load_scenario(FIG4, ['simulation.aero="none"']).simulation.aero == "none"
    assert load_scenario(FIG4, ["simulation.aero=none"]).simulation.aero == "none"  # bare word
    with pytest.raises(InputError, match=r"^--set: simulation\.durration_s: unknown key"):
        load_scenario(FIG4, ["simulation.durration_s=20"])
    with pytest.raises(InputError, match=r"^--set: simulation\.duration_s: expected a number > 0"):
        load_scenario(FIG4, ["simulation.duration_s=0"])
    with pytest.raises(InputError, match="expected key=value"):
        load_scenario(FIG4, ["simulation.duration_s"])


def test_seed_draws_the_random_initial_attitude() -> None:
    recovery = next(p for p in builtin_scenarios() if p.stem == "attitude_recovery")
    a = load_scenario(recovery, seed=3)
    b = load_scenario(recovery, seed=3)
    c = load_scenario(recovery, seed=4)
    params = a.vehicle_params()
    qa, qb, qc = (np.array(s.initial_state(params).attitude) for s in (a, b, c))
    assert np.array_equal(qa, qb)
    assert not np.allclose(qa, qc)
    assert a.simulation.seed == 3
    # Within the requested bounds: tilt <= 90 deg.
    for seed in range(10):
        q = np.array(load_scenario(recovery, seed=seed).initial_state(params).attitude)
        nose = quat.body_to_ned(q)[:, 0]
        assert math.degrees(math.acos(-nose[2])) <= 90.0 + 1e-9


def test_tilt_leans_the_nose_toward_the_given_azimuth() -> None:
    scenario = load_scenario(
        FIG4, ["initial.tilt_deg=30", "initial.tilt_toward_deg=90", "initial.heading_deg=45"]
    )
    q = np.array(scenario.initial_state(scenario.vehicle_params()).attitude)
    nose = quat.body_to_ned(q)[:, 0]
    assert nose == pytest.approx([0.0, math.sin(math.radians(30)), -math.cos(math.radians(30))], abs=1e-12)


def test_scenarios_pickle() -> None:
    scenario = load_scenario(FIG4, ["vehicle.overrides.mass.mass_kg=0.4"])
    assert pickle.loads(pickle.dumps(scenario)) == scenario


def test_transition_scenarios_fly_the_papers_figure7_path() -> None:
    """Both Fig. 7 scenarios spell out the path in TOML; it must stay the one the tests check."""
    from tailsitter.paths import figure7_path

    expected = figure7_path()
    for name in ("fig7_longitudinal", "fig7_transition_6dof"):
        path = load_scenario(name).reference.path()
        assert path.segments == expected.segments, name
        assert path.duration_s == pytest.approx(350.0)


def test_bad_path_segment_is_named(tmp_path: Path) -> None:
    source = next(p for p in builtin_scenarios() if p.stem == "fig7_longitudinal")
    path = _edited(tmp_path, 'kind = "climb"', 'kind = "soar"', source)
    with pytest.raises(InputError, match=r"reference\.segments\[1\]\.kind: unknown segment kind 'soar'"):
        load_scenario(path)
    path = _edited(tmp_path, "rate_m_s = 0.4", "rate_m_s = -0.4", source)
    with pytest.raises(InputError, match=r"reference\.segments\[1\]\.rate_m_s: expected a number > 0"):
        load_scenario(path)


def test_6dof_scenario_builds_the_tested_figure7_policy(
    pogo: VehicleParams, figure7_policy: TrajectoryController
) -> None:
    """The scenario file flies the policy test_transition_6dof.py verifies, gain for gain (its
    transitions dashed there, as here; the file plans them)."""
    scenario = load_scenario("fig7_transition_6dof", ['controller.transition="dash"'])
    built = build_policy(scenario, pogo)
    assert isinstance(built, TrajectoryController)
    tested = figure7_policy
    assert built.aero is not None
    for name in ("gains", "hover_gains", "lateral", "transitions", "pitch_rate_limit_rad_s", "rate_hz"):
        assert getattr(built, name) == getattr(tested, name), name
    assert built.attitude.gains == tested.attitude.gains
    assert built.attitude.ki == pytest.approx(tested.attitude.ki, rel=1e-12)
    assert built.path.segments == tested.path.segments


def test_strip_model_generator_needs_the_full_aerodynamics(tmp_path: Path) -> None:
    source = next(p for p in builtin_scenarios() if p.stem == "fig7_transition_6dof")
    path = _edited(tmp_path, 'aero = "full"', 'aero = "hover"', source)
    with pytest.raises(InputError, match=r"controller\.trajectory\.generator: .*aero = \"full\""):
        load_scenario(path)
    path = _edited(tmp_path, "wind_ned_m_s = [0.0, 0.0, 0.0]", "wind_ned_m_s = [2.0, 0.0, 0.0]", source)
    with pytest.raises(InputError, match=r"simulation\.wind_ned_m_s: .*still air"):
        load_scenario(path)
    path = _edited(tmp_path, 'generator = "strip_model"', 'generator = "point_mass"', source)
    with pytest.raises(InputError, match=r"controller\.transition: planned transitions need .*strip_model"):
        load_scenario(path)
    path = _edited(tmp_path, 'transition = "planned"', 'transition = "dash"', path)
    with pytest.raises(InputError, match=r"controller\.trajectory\.hover_\*: used by .*strip_model"):
        load_scenario(path)
    path = _edited(tmp_path, "hover_ki_per_s3 = 0.1", "hover_ki_per_s3 = 1.1", source)
    # kp kd = 0.64 * 1.6 = 1.024: the third-order error dynamics' Routh-Hurwitz bound.
    with pytest.raises(
        InputError, match=r"controller\.trajectory\.hover_ki_per_s3: expected less than .* 1\.024"
    ):
        load_scenario(path)
    path = _edited(tmp_path, "throw_fraction = 0.8", "throw_fraction = 1.5", source)
    with pytest.raises(
        InputError, match=r"controller\.transitions\.throw_fraction: expected a number .*<= 1"
    ):
        load_scenario(path)


def test_implausible_runs_are_refused_with_their_reason() -> None:
    """A step below 10 us, or more physics steps than simulation.max_physics_steps (10 M by
    default: 7200 s at 1 ms is 7.2 M and passes), unless the cap is raised on purpose."""
    with pytest.raises(InputError, match=r"^--set: simulation.timestep_s: expected a number >= 1e-05"):
        load_scenario("fig4_hover", ["simulation.timestep_s=1e-9"])
    load_scenario("fig4_hover", ["simulation.duration_s=7200"])
    with pytest.raises(InputError, match=r"is 2e\+07 physics steps, more than simulation.max_physics_steps"):
        load_scenario("fig4_hover", ["simulation.timestep_s=1e-5", "simulation.duration_s=200"])
    raised = [
        "simulation.timestep_s=1e-5",
        "simulation.duration_s=200",
        "simulation.max_physics_steps=20000000",
    ]
    assert load_scenario("fig4_hover", raised).simulation.max_physics_steps == 20_000_000


def test_a_vehicle_value_from_set_is_blamed_on_set() -> None:
    with pytest.raises(InputError, match=r"^--set: vehicle.overrides.mass.inertia_kg_m2: "):
        load_scenario("fig4_hover", ["vehicle.overrides.mass.inertia_kg_m2=[18000, 170000, 170000]"])


def test_a_check_across_keys_blames_the_key_that_was_set(tmp_path: Path) -> None:
    """A check that compares two keys names the one --set changed, not the one the check
    happens to be written about: 0.7 kg is more than 10,000 rpm lifts (1.77 x 0.35 kg), and
    100 Hz is 3.33 steps of 3 ms. Without --set the scenario's own key and line stay named."""
    with pytest.raises(
        InputError, match=r"^--set: model_error\.overrides\.mass\.mass_kg: maximum thrust 6\.09 N cannot lift"
    ):
        load_scenario("fig4_hover", ["model_error.overrides.mass.mass_kg=0.7"])
    with pytest.raises(InputError, match=r"^--set: vehicle\.overrides\.mass\.mass_kg: maximum thrust"):
        load_scenario("fig4_hover", ["vehicle.overrides.mass.mass_kg=0.7"])
    with pytest.raises(InputError, match=r"^--set: simulation\.timestep_s: the control .*\(3\.33333 steps"):
        load_scenario("fig4_hover", ["simulation.timestep_s=0.003"])
    with pytest.raises(InputError, match=r"^--set: controller\.rate_hz: the control period"):
        load_scenario("fig4_hover", ["controller.rate_hz=30"])
    with pytest.raises(InputError, match=r"^--set: simulation\.duration_s: must be a whole number of"):
        load_scenario("fig4_hover", ["simulation.duration_s=10.005"])
    text = resolve("fig4_hover").read_text().replace("timestep_s = 0.001", "timestep_s = 0.003", 1)
    assert "timestep_s = 0.003" in text
    path = tmp_path / "odd_step.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=rf"^{path}:\d+: controller\.rate_hz: the control period"):
        load_scenario(path)


def _gust(length_m: float) -> str:
    return (
        f"wind.gusts=[{{start_s = 1.0, velocity_ned_m_s = [1, 0, 0], length_m = {length_m}, "
        "penetration_speed_m_s = 2.0}]"
    )


def test_wind_keys_are_validated_and_need_a_freestream(tmp_path: Path) -> None:
    """[wind] is checked like every table: the hover model has no freestream (so wind there
    is refused, not ignored), Dryden needs a mean wind to scale from, a gust needs a length,
    the strip-model generator flies no mean wind (a gust it meets as a disturbance); a good
    [wind] table loads."""
    full = ["simulation.aero=full"]
    with pytest.raises(InputError, match=r"^--set: wind\.speed_6m_m_s: wind needs aero"):
        load_scenario(FIG4, ["wind.speed_6m_m_s=2.0"])
    with pytest.raises(InputError, match=r"^--set: wind\.gusts: wind needs aero"):
        load_scenario(
            FIG4,
            [_gust(5.0)],
        )
    with pytest.raises(
        InputError, match=r"wind\.turbulence: Dryden's intensities scale with wind\.speed_6m_m_s"
    ):
        load_scenario(FIG4, [*full, "wind.turbulence=dryden"])
    with pytest.raises(InputError, match=r"wind\.gusts\[0\]\.length_m: expected a number > 0"):
        load_scenario(
            FIG4,
            [
                *full,
                _gust(0.0),
            ],
        )
    with pytest.raises(InputError, match=r"wind\.speeed_6m_m_s: unknown key; expected one of: from_deg"):
        load_scenario(FIG4, [*full, "wind.speeed_6m_m_s=1.0"])
    with pytest.raises(InputError, match=r"wind\.profile: expected one of 'uniform', 'log', 'power'"):
        load_scenario(FIG4, [*full, "wind.profile=exponential"])
    with pytest.raises(
        InputError, match=r"^--set: wind\.speed_6m_m_s: \"strip_model\" inverts the loads in still air"
    ):
        load_scenario("fig7_transition_6dof", ["wind.speed_6m_m_s=1.0"])  # from 0 deg: a head wind
    windy = load_scenario("hover_turbulence")
    assert windy.wind.turbulence == "dryden"
    assert windy.wind.speed_6m_m_s > 0.0
    # The turbulence steps no finer than the physics: below 1e-5 s (the finest physics step)
    # the schema refuses it, below the scenario's own step the scenario does (naming the one set).
    with pytest.raises(InputError, match=r"^--set: wind\.turbulence_step_s: expected a number >= 1e-05"):
        load_scenario("hover_turbulence", ["wind.turbulence_step_s=1e-6"])
    with pytest.raises(InputError, match=r"^--set: wind\.turbulence_step_s: expected at least simulation"):
        load_scenario("hover_turbulence", ["wind.turbulence_step_s=1e-4"])
    path = tmp_path / "fine_air.toml"
    text = resolve("hover_turbulence").read_text()
    path.write_text(text.replace("[wind]", "[wind]\nturbulence_step_s = 0.002"))
    assert load_scenario(path).wind.turbulence_step_s == 0.002
    with pytest.raises(InputError, match=r"^--set: simulation\.timestep_s: expected at least simulation"):
        load_scenario(path, ["simulation.timestep_s=0.005"])
    fine = ["simulation.timestep_s=1e-4", "wind.turbulence_step_s=1e-4"]
    assert load_scenario("hover_turbulence", fine).wind.turbulence_step_s == 1e-4


def test_the_estimate_needs_sensors_on_the_vehicle_and_the_6dof_plant(tmp_path: Path) -> None:
    """state_source = "estimate" turns the sensors on; a vehicle file without [sensors]
    cannot fly it (one line naming the key); the point-mass plant has no sensors."""
    scenario = load_scenario(FIG4, ["controller.state_source=estimate"])
    assert scenario.uses_sensors
    assert not load_scenario(FIG4).uses_sensors
    with pytest.raises(
        InputError, match=r"controller\.state_source: the estimator flies the 6-DOF plant only"
    ):
        load_scenario("fig7_longitudinal", ["controller.state_source=estimate"])
    bare = tmp_path / "bare.toml"
    text = (Path(__file__).parents[1] / "models" / "pogo.toml").read_text()
    bare.write_text(text[: text.index("[sensors.imu]")])
    no_sensors = load_scenario(FIG4, [f'vehicle.model="{bare}"', "sensors.enabled=true"])
    assert no_sensors.vehicle_params().sensors is None
    with pytest.raises(InputError, match=r"sensors\.enabled: the vehicle 'bare' has no \[sensors\] tables"):
        check_flight(no_sensors)
    with pytest.raises(InputError, match=r"sensors\.enabled: the sensors fly on the 6-DOF plant only"):
        load_scenario("fig7_longitudinal", ["sensors.enabled=true"])
    with pytest.raises(InputError, match=r"wind: the point-mass model flies still air"):
        load_scenario("fig7_longitudinal", ["simulation.aero=full", "wind.speed_6m_m_s=5.0"])
    with pytest.raises(InputError, match=r"simulation\.wind_ned_m_s: the point-mass model flies still air"):
        load_scenario("fig7_longitudinal", ["simulation.aero=full", "simulation.wind_ned_m_s=[1, 0, 0]"])
    slow_imu = load_scenario(FIG4, ["sensors.enabled=true", "vehicle.overrides.sensors.imu.rate_hz=50.0"])
    with pytest.raises(
        InputError, match=r"vehicle sensors\.imu\.rate_hz\): must equal the control rate 100 Hz"
    ):
        check_flight(slow_imu)


def test_the_strip_model_flies_a_mean_wind_across_its_path_only() -> None:
    """The wing-borne generator and the planned transitions invert the loads in the path's
    vertical plane in still air: a mean wind across the path (which that plane does not see)
    is flown, along it or vertically at most 0.1 m/s (PLANE_WIND_TOLERANCE_M_S: the dash's
    tip-over crashed in a 0.25 m/s head wind). fig7 flies north (heading 0 deg): the west
    wind of hover_turbulence is across it; on a path heading east it is a tail wind."""
    across = ["wind.speed_6m_m_s=1.0", "wind.from_deg=270.0", 'wind.turbulence="dryden"']
    assert load_scenario("fig7_transition_6dof", across).wind.speed_6m_m_s == 1.0
    with pytest.raises(InputError, match=r"^--set: wind\.from_deg: .* 1\.000 m/s along the path's heading"):
        load_scenario("fig7_transition_6dof", [*across, "reference.path_heading_deg=90.0"])
    # The tolerance, with a steady wind: 0.09 m/s along the path is flown, 0.11 refused.
    load_scenario("fig7_transition_6dof", ["simulation.wind_ned_m_s=[0.09, 1.0, 0.0]"])
    with pytest.raises(InputError, match=r"simulation\.wind_ned_m_s: .* 0\.110 m/s along"):
        load_scenario("fig7_transition_6dof", ["simulation.wind_ned_m_s=[0.11, 1.0, 0.0]"])
    with pytest.raises(InputError, match=r"simulation\.wind_ned_m_s: .* 0\.300 m/s vertically"):
        load_scenario("fig7_transition_6dof", ["simulation.wind_ned_m_s=[0.0, 0.0, 0.3]"])
