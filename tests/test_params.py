"""Vehicle parameter files: loading, derived geometry, provenance and validation."""

from __future__ import annotations

import math
import re
from pathlib import Path

import pytest

from tailsitter import InputError, VehicleParams, load_vehicle, resources
from tailsitter.params import with_overrides

POGO_TOML = resources.models_dir() / "pogo.toml"


def test_pogo_values_are_read_from_the_file(pogo: VehicleParams) -> None:
    assert pogo.name == "pogo"
    assert pogo.mass.mass_kg == 0.35
    assert pogo.mass.inertia_kg_m2 == (0.0018, 0.017, 0.017)
    assert pogo.propeller.diameter_m == 0.2032
    assert pogo.propeller.spin_direction == 1


def test_root_chord_reproduces_the_measured_wing_area(pogo: VehicleParams) -> None:
    # Trapezoid area by hand: (c_root + c_tip) / 2 * span must give the kit's 370 sq in.
    wing = pogo.wing
    assert (wing.root_chord_m + wing.tip_chord_m) / 2 * wing.span_m == pytest.approx(
        370 * 0.0254**2, rel=1e-3
    )


def test_max_thrust_by_hand(pogo: VehicleParams) -> None:
    # Eq. 1 at 10,000 rpm: 0.105 * 1.225 * (10000/60)^2 * 0.2032^4.
    assert pogo.max_thrust_n == pytest.approx(0.105 * 1.225 * (10000 / 60) ** 2 * 0.2032**4, rel=1e-12)
    # Hover needs about 0.75 of full speed, the throttle range of Fig. 4a (0.7 to 1.0).
    assert math.sqrt(pogo.weight_n / pogo.max_thrust_n) == pytest.approx(0.75, abs=0.01)


def test_every_parameter_carries_its_provenance() -> None:
    tags = ("[MEASURED-PUBLIC]", "[DERIVED]", "[ASSUMED]")
    for line in POGO_TOML.read_text().splitlines():
        if re.match(r"^\s*[a-z_]+\s*=", line):
            assert any(tag in line for tag in tags), f"no provenance tag on: {line}"


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "vehicle.toml"
    path.write_text(text)
    return path


def _edited(tmp_path: Path, old: str, new: str) -> Path:
    text = POGO_TOML.read_text()
    assert old in text
    return _write(tmp_path, text.replace(old, new, 1))


@pytest.mark.parametrize(
    ("old", "new", "key", "fragment"),
    [
        ("mass_kg = 0.35 ", "mass_kg = -0.35 ", "mass.mass_kg", "expected a number > 0"),
        ("mass_kg = 0.35 ", 'mass_kg = "heavy" ', "mass.mass_kg", "expected a number"),
        ("span_m = 0.65 ", "span_m = 0.65\nspan_ft = 2.1 ", "wing.span_ft", "unknown key"),
        ("chord_m = 0.10 ", "chord_m = 0.2 ", "elevons.chord_m", "does not fit"),
        ("outer_m = 0.30 ", "outer_m = 0.40 ", "elevons.outer_m", "beyond the wing tip"),
        (
            "inertia_kg_m2 = [0.0018, 0.017, 0.017]",
            "inertia_kg_m2 = [0.0018, 0.017]",
            "mass.inertia_kg_m2",
            "3 numbers",
        ),
        (
            "inertia_kg_m2 = [0.0018, 0.017, 0.017]",
            "inertia_kg_m2 = [0.04, 0.017, 0.017]",
            "mass.inertia_kg_m2",
            "Ixx + Iyy >= Izz",
        ),
        ("spin_direction = 1 ", "spin_direction = 2 ", "propeller.spin_direction", "one of 1, -1"),
        (
            "max_speed_rpm = 10000 ",
            "max_speed_rpm = 5000 ",
            "propeller.max_speed_rpm",
            "cannot lift",
        ),
        (
            "tip_chord_m = 0.12 ",
            "tip_chord_m = 0.5 ",
            "wing.tip_chord_m",
            "less than the mean chord",
        ),
    ],
)
def test_invalid_values_name_the_file_the_key_and_the_line(
    tmp_path: Path, old: str, new: str, key: str, fragment: str
) -> None:
    path = _edited(tmp_path, old, new)
    with pytest.raises(InputError) as caught:
        load_vehicle(path)
    error = caught.value
    assert error.source == str(path)
    assert error.key == key
    assert fragment in error.message
    message = str(error)
    assert "\n" not in message
    assert message.startswith(f"{path}:")
    # The reported line is the one holding the key (or its table, for a missing key).
    assert error.line is not None
    line = path.read_text().splitlines()[error.line - 1]
    assert key.split(".")[-1] in line or f"[{key.split('.')[0]}]" in line


def test_missing_key_is_reported_with_its_table(tmp_path: Path) -> None:
    path = _edited(tmp_path, "gravity_m_s2 = 9.81 ", "# gravity removed ")
    with pytest.raises(InputError, match=r"environment\.gravity_m_s2: missing; expected a number"):
        load_vehicle(path)


def test_missing_table_is_reported(tmp_path: Path) -> None:
    text = POGO_TOML.read_text().split("[servo]")[0]
    path = _write(tmp_path, text)
    with pytest.raises(InputError, match=r"servo: missing; expected a table"):
        load_vehicle(path)


def test_toml_syntax_error_gives_the_line(tmp_path: Path) -> None:
    path = _edited(tmp_path, "mass_kg = 0.35 ", "mass_kg = = 0.35 ")
    expected = 1 + next(i for i, line in enumerate(path.read_text().splitlines()) if "= =" in line)
    with pytest.raises(InputError, match=rf"TOML syntax error: .*at line {expected}\b") as caught:
        load_vehicle(path)
    assert caught.value.line == expected


def test_missing_file_and_unknown_name(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="no such file"):
        load_vehicle(tmp_path / "absent.toml")
    with pytest.raises(InputError, match="unknown built-in vehicle 'gogo'; expected one of: pogo"):
        load_vehicle("gogo")


def test_overrides_are_validated(pogo: VehicleParams) -> None:
    heavier = with_overrides(pogo, {"mass.mass_kg": 0.4}, "--set")
    assert heavier.mass.mass_kg == 0.4
    assert pogo.mass.mass_kg == 0.35  # the original is untouched (frozen)
    with pytest.raises(InputError, match=r"--set: mass\.mass_kg: expected a number > 0"):
        with_overrides(pogo, {"mass.mass_kg": 0.0}, "--set")
    with pytest.raises(InputError, match=r"mass\.weight_kg: unknown vehicle parameter"):
        with_overrides(pogo, {"mass.weight_kg": 0.4}, "--set")


def test_parameters_are_frozen(pogo: VehicleParams) -> None:
    with pytest.raises(AttributeError):
        pogo.mass.mass_kg = 1.0  # type: ignore[misc]


def test_an_inertia_no_body_of_this_size_can_have_is_refused(pogo: VehicleParams) -> None:
    """Upper bound m R^2 (all the mass at the airframe's farthest reach, R < 0.6 m for the
    Pogo: 0.38 m tail to nose and 0.33 m wing semispan). The extreme a real Pogo could reach,
    all of its mass at the wing tips (Ixx = m b^2 / 4 = 0.037 kg m^2), passes; a units slip of
    g cm^2 for kg m^2 (1e7 times) does not."""
    m, b = pogo.mass.mass_kg, pogo.wing.span_m
    at_the_tips = m * b**2 / 4.0
    assert at_the_tips == pytest.approx(0.037, abs=1e-3)
    with_overrides(pogo, {"mass.inertia_kg_m2": [at_the_tips, at_the_tips, at_the_tips]}, "--set")
    slipped = [1e7 * i for i in pogo.mass.inertia_kg_m2]
    with pytest.raises(InputError, match=r"inertia_kg_m2: 1\.7e\+05 kg m\^2 is more than any 0\.35 kg body"):
        with_overrides(pogo, {"mass.inertia_kg_m2": slipped}, "--set")
    # Above m (0.6 m)^2 = 0.126 kg m^2 no Pogo-sized body goes.
    with pytest.raises(InputError, match="expected kg m"):
        with_overrides(pogo, {"mass.inertia_kg_m2": [0.07, 0.13, 0.13]}, "--set")
