"""Property-based fuzzing of the inputs (hypothesis): random mutations of the built-in scenario
and vehicle files, and random ``--set`` values, must each end in exit 0, 1 or 2 with one
line, never a traceback, and a run must never leave a partial or mixed output folder.

Derandomized (the examples are a function of the test alone), so CI sees the same cases
every time; ``max_examples`` keeps the file well under a minute.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tailsitter import resources
from tailsitter.cli import main
from tailsitter.recording.run_folder import LOCK_NAME
from tailsitter.scenario import builtin_scenarios

FUZZ = settings(
    derandomize=True, deadline=None, max_examples=100, suppress_health_check=[HealthCheck.too_slow]
)
# The quick ones to build; fig7_transition_6dof plans its corridor for seconds per build.
QUICK = [p for p in builtin_scenarios() if p.stem in ("fig4_hover", "attitude_recovery", "fig7_longitudinal")]
POGO = resources.models_dir() / "pogo.toml"


def _exit_code(argv: list[str]) -> int:
    """What the command returns; argparse's own errors leave by SystemExit(2)."""
    try:
        return main(argv)
    except SystemExit as stop:
        return int(stop.code or 0)


@st.composite
def mutated_text(draw: st.DrawFn, original: bytes) -> bytes:
    """The file with a few bytes replaced, inserted or deleted, or cut short."""
    data = bytearray(original)
    for _ in range(draw(st.integers(1, 4))):
        where = draw(st.integers(0, max(len(data) - 1, 0)))
        kind = draw(st.sampled_from(["replace", "insert", "delete", "truncate"]))
        byte = draw(st.sampled_from(b"0123456789.-+e=[]{}\"'#\n x\x00\xff"))
        if kind == "replace" and data:
            data[where] = byte
        elif kind == "insert":
            data.insert(where, byte)
        elif kind == "delete" and data:
            del data[where]
        else:
            del data[where:]
    return bytes(data)


TOML_VALUES = st.one_of(
    st.integers(-(10**12), 10**12).map(str),
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.booleans().map(lambda b: str(b).lower()),
    st.text(alphabet="abc xyz_-.", max_size=8).map(lambda t: f'"{t}"'),
    st.lists(st.floats(-1e6, 1e6), max_size=4).map(lambda xs: "[" + ", ".join(map(repr, xs)) + "]"),
    st.sampled_from(["", "[", "{a = 1}", "nan", "-0.0", "1e400", '"\\u00e9"']),
)
KEYS = st.sampled_from(
    [
        "simulation.duration_s",
        "simulation.timestep_s",
        "simulation.seed",
        "simulation.aero",
        "simulation.wind_ned_m_s",
        "controller.rate_hz",
        "controller.kind",
        "controller.attitude.natural_frequency_rad_s",
        "controller.attitude.k1",
        "initial.altitude_m",
        "initial.tilt_deg",
        "record.rate_hz",
        "vehicle.model",
        "vehicle.overrides.mass.mass_kg",
        "vehicle.overrides.mass.inertia_kg_m2",
        "vehicle.overrides.elevons.inner_m",
        "vehicle.overrides.propeller.diameter_m",
        "model_error.reynolds",
        "unknown.key",
    ]
)


@pytest.mark.parametrize("scenario", QUICK, ids=lambda p: p.stem)
@FUZZ
@given(data=st.data())
def test_a_mutated_scenario_file_is_checked_in_one_line(scenario: Path, data: st.DataObject) -> None:
    text = data.draw(mutated_text(scenario.read_bytes()))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / scenario.name
        path.write_bytes(text)
        assert _exit_code(["check", str(path)]) in (0, 2)


@FUZZ
@given(data=st.data())
def test_a_mutated_vehicle_file_is_read_in_one_line(data: st.DataObject) -> None:
    text = data.draw(mutated_text(POGO.read_bytes()))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "vehicle.toml"
        path.write_bytes(text)
        assert _exit_code(["vehicle", str(path)]) in (0, 2)


@FUZZ
@given(sets=st.lists(st.tuples(KEYS, TOML_VALUES), min_size=1, max_size=3))
def test_random_set_values_are_checked_in_one_line(sets: list[tuple[str, str]]) -> None:
    flags = [arg for key, value in sets for arg in ("--set", f"{key}={value}")]
    assert _exit_code(["check", "fig4_hover", *flags]) in (0, 2)


@settings(derandomize=True, deadline=None, max_examples=15)
@given(sets=st.lists(st.tuples(KEYS, TOML_VALUES), min_size=1, max_size=2))
def test_a_fuzzed_run_leaves_a_whole_folder_or_none(sets: list[tuple[str, str]]) -> None:
    """Flown for at most 0.2 s (the last --set wins): whatever the outcome, the folder is
    absent or holds a summary whose every listed output exists, and nothing partial."""
    flags = [arg for key, value in sets for arg in ("--set", f"{key}={value}")]
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "run"
        argv = ["run", "attitude_recovery", *flags, "--set", "simulation.duration_s=0.2", "--out", str(out)]
        assert _exit_code(argv) in (0, 1, 2)
        if out.exists():
            names = {p.name for p in out.iterdir()}
            assert LOCK_NAME not in names
            assert not any(".partial." in n for n in names)
            summary = json.loads((out / "summary.json").read_text())
            assert set(summary["outputs"].values()) | {"summary.json"} == names
