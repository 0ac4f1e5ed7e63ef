"""Sweep files: the documented TOML schema, loading and validation.

A sweep flies one base scenario many times, each run with its own values of the swept keys
(any key ``--set`` accepts) and its own seed. It is validated once on load, like a scenario:
every unknown key, wrong type, bad distribution and swept key the scenario refuses is one
:class:`~tailsitter.errors.InputError` naming the sweep file, the key (and its line) and what
was expected. The schema (every key optional unless marked required)::

    description = "..."            # required: what the sweep asks
    name = "hover_robustness"      # default: the file's stem
    scenario = "fig4_hover"        # required: a built-in scenario or a .toml path (relative to this file)
    runs = 200                     # required: how many runs (a multiple of the grid's points)
    seed = 0                       # the master seed: every run's samples and simulation seed

    [set]                          # --set overrides of the base scenario, for every run
    simulation.duration_s = 20.0

    [[parameters]]                 # one swept quantity per table
    key = "model_error.overrides.mass.mass_kg"   # the scenario key it sets ...
    # keys = ["a.b", "c.d"]        # ... or several, each given the same sample (name required)
    # name = "mass_scale"          # its column; default the key (":scale" / ":offset" appended)
    distribution = "uniform"       # "uniform" (low, high), "normal" (mean, std),
                                   # "log_uniform" (low, high > 0), "choice" (values, weights),
                                   # "grid" (values, or low, high, count: evenly spaced)
    low = 0.8
    high = 1.2
    relative = "scale"             # "value" (default): the sample is the key's value;
                                   # "scale": it multiplies the nominal value; "offset": it is
                                   # added to it (every element of a vector, by the same sample)

The nominal value of a key is the base scenario's: for ``vehicle.overrides.*`` the vehicle
parameter the scenario flies (its file and overrides), for ``model_error.overrides.*`` the
flown vehicle's (the design vehicle with the model error applied). ``model_error`` keys change
the flown vehicle only, every controller keeping the one it was designed on: what a
robustness sweep wants. ``simulation.seed`` is not a key of a sweep: each run's seed is drawn
from the master seed and the run's index (:mod:`tailsitter.sweep.sampling`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Literal

from tailsitter import resources, schema
from tailsitter.batch import copy_scenarios
from tailsitter.errors import FieldError, InputError
from tailsitter.scenario import Scenario, copy_table, resolve, set_dotted

Scalar = bool | int | float | str
Distribution = Literal["uniform", "normal", "log_uniform", "choice", "grid"]
Relative = Literal["value", "scale", "offset"]

# What each distribution reads; any other of these keys given is an error, not ignored.
_USES: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "log_uniform": ("low", "high"),
    "choice": ("values", "weights"),
    "grid": ("values", "low", "high", "count"),
}
_OPTIONAL = ("low", "high", "mean", "std", "count", "weights", "values")
# Columns of runs.parquet that are not parameters (a parameter may not take their names).
RESERVED_COLUMNS = ("run", "seed", "status", "message", "wall_time_s", "simulated_time_s", "physics_steps")
RESERVED_PREFIXES = ("tracking.", "estimation.")
_KEY = re.compile(r"^[A-Za-z0-9_-]+(\.[A-Za-z0-9_-]+)*$")


@dataclasses.dataclass(frozen=True)
class ParameterSpec:
    """One swept quantity: the scenario key(s) it sets, its distribution, how a sample maps to
    the key's value. ``values`` (choice and grid) is filled by the loader: numbers, strings or
    booleans, all of one kind. Checked by :meth:`check` once ``values`` is in."""

    distribution: Distribution
    key: str = ""
    keys: tuple[str, ...] = ()
    name: str = ""
    relative: Relative = "value"
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = schema.spec(None, gt=0.0)
    count: int | None = schema.spec(None, ge=2, le=100_000)
    weights: tuple[float, ...] | None = schema.spec(None, ge=0.0)
    values: tuple[Scalar, ...] = ()

    @property
    def targets(self) -> tuple[str, ...]:
        """The scenario keys this parameter sets."""
        return self.keys if self.keys else (self.key,)

    @property
    def column(self) -> str:
        """Its column in runs.parquet (and the name of its random stream)."""
        if self.name:
            return self.name
        return self.key if self.relative == "value" else f"{self.key}:{self.relative}"

    @property
    def grid_points(self) -> tuple[Scalar, ...]:
        """A grid's points, in order (empty for a random distribution)."""
        if self.distribution != "grid":
            return ()
        if self.values:
            return self.values
        assert self.low is not None
        assert self.high is not None
        assert self.count is not None
        step = (self.high - self.low) / (self.count - 1)
        # low + i step, the last exactly high: the points a reader computes by hand.
        return tuple(self.high if i == self.count - 1 else self.low + i * step for i in range(self.count))

    def centre(self) -> Scalar:
        """A representative sample (the middle of the distribution), for checking at load that
        the scenario accepts the key."""
        if self.distribution == "uniform":
            assert self.low is not None
            assert self.high is not None
            return 0.5 * (self.low + self.high)
        if self.distribution == "normal":
            assert self.mean is not None
            return self.mean
        if self.distribution == "log_uniform":
            assert self.low is not None
            assert self.high is not None
            return math.sqrt(self.low * self.high)
        return self.values[0] if self.values else self.grid_points[0]

    def check(self) -> None:
        """The cross-field rules; a :class:`FieldError` relative to this table."""
        if bool(self.key) == bool(self.keys):
            raise FieldError("key", "expected key (one scenario key) or keys (several), exactly one of them")
        for i, target in enumerate(self.targets):
            where = f"keys[{i}]" if self.keys else "key"
            if not _KEY.match(target):
                raise FieldError(
                    where, f"{target!r}: expected a dotted scenario key, e.g. simulation.duration_s"
                )
            if target == "simulation.seed" or target.startswith("simulation.seed."):
                raise FieldError(
                    where, "each run's seed comes from the sweep's seed and its index; not a key"
                )
        if len(set(self.targets)) != len(self.targets):
            raise FieldError("keys", "a key listed twice")
        if self.keys and not self.name:
            raise FieldError("name", "missing; expected a column name for a parameter of several keys")
        uses = _USES[self.distribution]
        for field in _OPTIONAL:
            if field not in uses and _given(getattr(self, field)):
                listed = ", ".join(uses)
                raise FieldError(field, f"not used by a {self.distribution} distribution (it reads {listed})")
        if self.distribution in ("uniform", "log_uniform"):
            low, high = _need(self.low, "low"), _need(self.high, "high")
            if self.distribution == "log_uniform" and low <= 0.0:
                raise FieldError("low", f"expected a number > 0 for a log-uniform distribution, got {low!r}")
            if not low < high:
                raise FieldError("high", f"expected a number > low = {low!r}, got {high!r}")
        elif self.distribution == "normal":
            _need(self.mean, "mean")
            _need(self.std, "std")
        elif self.distribution == "choice":
            if not self.values:
                raise FieldError("values", "missing; expected a list of the values to choose from")
            if self.weights is not None:
                if len(self.weights) != len(self.values):
                    raise FieldError("weights", f"expected {len(self.values)} weights, one per value")
                if not sum(self.weights) > 0.0:
                    raise FieldError("weights", "expected at least one weight > 0")
        elif self.values:  # a grid of given points
            for field in ("low", "high", "count"):
                if _given(getattr(self, field)):
                    raise FieldError(field, "a grid has values, or low, high and count, not both")
        else:
            low, high = _need(self.low, "low"), _need(self.high, "high")
            _need(self.count, "count")
            if not low < high:
                raise FieldError("high", f"expected a number > low = {low!r}, got {high!r}")
        if self.relative != "value" and any(isinstance(v, bool | str) for v in self.values):
            raise FieldError("values", f"expected numbers for relative = {self.relative!r}")
        bad = ',"\n\r'
        if any(c in bad for c in self.column) or not self.column.strip():
            raise FieldError("name", f"{self.column!r}: expected a column name without commas or quotes")
        if self.column in RESERVED_COLUMNS or self.column.startswith(RESERVED_PREFIXES):
            raise FieldError("name", f"{self.column!r} is the name of a result column; choose another")


def _given(value: Any) -> bool:
    return value is not None and value != ()


def _need(value: float | None, key: str) -> float:
    if value is None:
        raise FieldError(key, "missing; expected a number")
    return value


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A sweep file, validated. ``set`` holds the base scenario's overrides (dotted keys);
    ``source`` is the file it was read from (set by the loader, not a key of the file)."""

    description: str
    scenario: str
    runs: int = schema.spec(ge=1, le=10_000_000)
    seed: int = schema.spec(0, ge=0)
    name: str = ""
    set: schema.Settings = dataclasses.field(default_factory=schema.Settings)
    parameters: tuple[ParameterSpec, ...] = ()
    source: str = ""

    @property
    def grid_size(self) -> int:
        """How many points the grid parameters' product has (1 without a grid)."""
        return math.prod(len(p.grid_points) for p in self.parameters if p.distribution == "grid")


@dataclasses.dataclass(frozen=True)
class Sweep:
    """A sweep ready to fly: its file, the base scenario (``[set]`` applied), the nominal
    value of each relative parameter's keys, and the fingerprint ``--resume`` checks."""

    spec: SweepSpec
    base: Scenario
    nominals: Mapping[str, Any]
    fingerprint: str

    @property
    def name(self) -> str:
        return self.spec.name


def builtin_sweeps_dir() -> Path:
    """The built-in sweep files: ``scenarios/sweeps/`` (package data of ``tailsitter.scenarios``)."""
    return resources.scenarios_dir() / "sweeps"


def builtin_sweeps() -> list[Path]:
    return sorted(builtin_sweeps_dir().glob("*.toml"))


def resolve_sweep(name_or_path: str | Path) -> Path:
    """A built-in sweep name (``hover_robustness``) or a file path."""
    text = str(name_or_path)
    if isinstance(name_or_path, Path) or text.endswith(".toml") or "/" in text:
        return Path(name_or_path)
    path = builtin_sweeps_dir() / f"{text}.toml"
    if not path.is_file():
        known = ", ".join(p.stem for p in builtin_sweeps()) or "none"
        raise InputError(text, None, f"no such built-in sweep; expected one of: {known}, or a .toml path")
    return path


def load_sweep(name_or_path: str | Path) -> Sweep:
    """Read and validate a sweep file, build its base scenario and check every swept key on it
    (at the centre of its distribution), so that a sweep that loads will fly."""
    path = resolve_sweep(name_or_path)
    table = schema.read_toml(path)
    text = path.read_text(encoding="utf-8")

    def bad(error: FieldError) -> InputError:
        return InputError(str(path), error.key, error.message, schema.locate(text, error.key))

    if "source" in table:
        raise bad(FieldError("source", "unknown key"))
    raw_parameters = table.pop("parameters", [])
    table.setdefault("name", path.stem)
    table["source"] = str(path)
    try:
        spec = schema.build(SweepSpec, table)
        parameters = _parameters(raw_parameters)
        spec = dataclasses.replace(spec, parameters=parameters)
        _check_sweep(spec)
    except FieldError as error:
        raise bad(error) from None
    base = _base_scenario(spec, path, text)
    nominals = _nominals(spec, base, path, text)
    _check_on_scenario(spec, base, nominals, path, text)
    return Sweep(spec, base, nominals, _fingerprint(spec, base))


def _parameters(raw: Any) -> tuple[ParameterSpec, ...]:
    if not isinstance(raw, list):
        raise FieldError("parameters", "expected an array of tables ([[parameters]])")
    out = []
    for i, table in enumerate(raw):
        prefix = f"parameters[{i}]"
        if not isinstance(table, Mapping):
            raise FieldError(prefix, f"expected a table, got {table!r}")
        values = _values(table["values"], f"{prefix}.values") if "values" in table else ()
        rest = {k: v for k, v in table.items() if k != "values"}
        parameter = dataclasses.replace(schema.build(ParameterSpec, rest, prefix=prefix), values=values)
        try:
            parameter.check()
        except FieldError as error:
            raise FieldError(f"{prefix}.{error.key}", error.message) from None
        out.append(parameter)
    return tuple(out)


def _values(raw: Any, key: str) -> tuple[Scalar, ...]:
    """A choice's or a grid's values: a non-empty list of numbers, strings or booleans, all of
    one kind (numbers all integers stay integers, else all become floats)."""
    if not isinstance(raw, list) or not raw:
        raise FieldError(key, f"expected a non-empty list of numbers, strings or booleans, got {raw!r}")
    kinds = set()
    for i, v in enumerate(raw):
        if isinstance(v, bool):
            kinds.add("boolean")
        elif isinstance(v, int | float):
            if not math.isfinite(v):
                raise FieldError(f"{key}[{i}]", f"expected a finite number, got {v!r}")
            kinds.add("number")
        elif isinstance(v, str):
            kinds.add("string")
        else:
            raise FieldError(f"{key}[{i}]", f"expected a number, a string or a boolean, got {v!r}")
    if len(kinds) > 1:
        raise FieldError(key, f"expected values of one kind, got {' and '.join(sorted(kinds))}s")
    if kinds == {"number"} and not all(isinstance(v, int) for v in raw):
        return tuple(float(v) for v in raw)
    return tuple(raw)


def _check_sweep(spec: SweepSpec) -> None:
    if not spec.description.strip():
        raise FieldError("description", "say what the sweep asks")
    seen: dict[str, int] = {}
    targets: dict[str, int] = {}
    for i, p in enumerate(spec.parameters):
        if p.column in seen:
            raise FieldError(
                f"parameters[{i}].name", f"{p.column!r} is parameters[{seen[p.column]}]'s column too"
            )
        seen[p.column] = i
        for target in p.targets:
            where = f"parameters[{i}].{'keys' if p.keys else 'key'}"
            for other, j in targets.items():
                if target == other or target.startswith(other + ".") or other.startswith(target + "."):
                    raise FieldError(where, f"{target!r} is also swept by parameters[{j}]")
            targets[target] = i
            for given, _ in spec.set:
                if target == given or target.startswith(given + ".") or given.startswith(target + "."):
                    raise FieldError(
                        where, f"{target!r} is also given in [set] ({given}): swept or set, not both"
                    )
    for given, _ in spec.set:
        if given == "simulation.seed":
            raise FieldError("set.simulation.seed", "each run's seed comes from the sweep's seed; not a key")
    if spec.runs % spec.grid_size:
        raise FieldError(
            "runs",
            f"expected a multiple of the grid's {spec.grid_size} points (each point run equally often), "
            f"got {spec.runs}",
        )


def _scenario_path(spec: SweepSpec, path: Path) -> Path:
    name = spec.scenario
    if name.endswith(".toml") or "/" in name:
        return path.parent / name
    try:
        return resolve(name)
    except InputError as error:
        raise InputError(str(path), "scenario", error.message) from None


def _base_scenario(spec: SweepSpec, path: Path, text: str) -> Scenario:
    """The base scenario with ``[set]`` applied; a bad key in ``[set]`` names the sweep file,
    a bad scenario file names itself."""
    scenario_path = _scenario_path(spec, path)
    table = schema.read_toml(scenario_path)
    if "source" in table:
        raise InputError(str(scenario_path), "source", "unknown key")
    given = spec.set.as_dict()
    for key, value in given.items():
        try:
            set_dotted(table, key, copy_table(list(value) if isinstance(value, tuple) else value), str(path))
        except InputError as error:
            raise InputError(
                str(path), f"set.{key}", error.message, schema.locate(text, f"set.{key}")
            ) from None
    table.setdefault("name", scenario_path.stem)
    table["source"] = str(scenario_path)

    def set_by(key: str) -> str | None:
        return next((g for g in given if key == g or key.startswith(g + ".")), None)

    try:
        scenario = schema.build(Scenario, table)
        scenario.plant_params()
    except FieldError as error:
        if set_by(error.key):
            key = f"set.{error.key}"
            raise InputError(str(path), key, error.message, schema.locate(text, key)) from None
        line = schema.locate(scenario_path.read_text(encoding="utf-8"), error.key)
        raise InputError(str(scenario_path), error.key, error.message, line) from None
    except InputError as error:
        if error.key is not None and set_by(error.key):
            key = f"set.{error.key}"
            raise InputError(str(path), key, error.message, schema.locate(text, key)) from None
        raise
    return scenario


def _lookup(table: Mapping[str, Any], dotted: str) -> Any:
    node: Any = table
    for part in dotted.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    return node


def _nominals(spec: SweepSpec, base: Scenario, path: Path, text: str) -> dict[str, Any]:
    """The base value of every key a relative parameter sets: a number or a list of numbers."""
    tables: dict[str, Any] = {}
    out: dict[str, Any] = {}
    for i, p in enumerate(spec.parameters):
        if p.relative == "value":
            continue
        for j, target in enumerate(p.targets):
            if target.startswith("vehicle.overrides."):
                where, rest = "vehicle", target.removeprefix("vehicle.overrides.")
            elif target.startswith("model_error.overrides."):
                where, rest = "plant", target.removeprefix("model_error.overrides.")
            else:
                where, rest = "scenario", target
            if where not in tables:
                source: Any = {"vehicle": base.vehicle_params, "plant": base.plant_params}.get(where)
                tables[where] = schema.as_table(base if source is None else source(), omit_none=True)
            value = _lookup(tables[where], rest)
            numeric = isinstance(value, int | float) and not isinstance(value, bool)
            vector = (
                isinstance(value, list)
                and value
                and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
            )
            if not (numeric or vector):
                key = f"parameters[{i}].{'keys' if p.keys else 'key'}"
                found = "it has none" if value is None else f"it is {value!r}"
                raise InputError(
                    str(path),
                    key,
                    f"{target}: relative = {p.relative!r} needs a nominal number (or list of numbers) "
                    f"in the base scenario; {found}",
                    schema.locate(text, key) if j == 0 else None,
                )
            out[target] = value
    return out


def _check_on_scenario(
    spec: SweepSpec, base: Scenario, nominals: Mapping[str, Any], path: Path, text: str
) -> None:
    """Each swept key set to its distribution's centre must give a scenario that loads: a
    misspelt key, or a distribution centred on a value the schema refuses, is found here, not
    as a sweep whose every run is invalid."""
    from tailsitter.sweep.sampling import applied

    for i, p in enumerate(spec.parameters):
        sample = p.centre()
        overrides = {target: applied(p, sample, nominals.get(target)) for target in p.targets}
        try:
            copy_scenarios(base, 1, overrides=[overrides])
        except InputError as error:
            key = f"parameters[{i}].{'keys' if p.keys else 'key'}"
            where = f"{error.key}: " if error.key else ""
            raise InputError(
                str(path),
                key,
                f"{where}{error.message} (with the distribution's centre, {sample!r})",
                schema.locate(text, key),
            ) from None


def _fingerprint(spec: SweepSpec, base: Scenario) -> str:
    """What identifies a sweep's rows: the validated sweep file (not its path) and the base
    scenario as flown. ``--resume`` refuses a folder of another fingerprint."""
    sweep = schema.as_table(dataclasses.replace(spec, source=""), omit_none=True)
    scenario = schema.as_table(dataclasses.replace(base, source=""), omit_none=True)
    text = json.dumps({"sweep": sweep, "scenario": scenario}, sort_keys=True, default=repr)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
