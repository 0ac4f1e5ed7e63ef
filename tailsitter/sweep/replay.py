"""A failed run's own folder (``--keep-failures``): its scenario as a TOML file that
``tailsitter run`` flies again as it was flown (the sampled values and the run's seed in
it), and the summary it ended with.

The scenario is written whole (every key, as validated), not as the base scenario plus
overrides: TOML has no includes, and a whole file still replays after the base one changes.
"""

from __future__ import annotations

import json
import math
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from tailsitter import schema
from tailsitter.batch import copy_scenarios
from tailsitter.recording.summary import write_summary
from tailsitter.sweep.results import atomic
from tailsitter.sweep.sampling import Job
from tailsitter.sweep.spec import Sweep
from tailsitter.sweep.work import Outcome

FAILURES = "failures"
_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def failure_folder(out: Path, index: int) -> Path:
    return out / FAILURES / f"run-{index:06d}"


def replay_table(sweep: Sweep, job: Job, outcome: Outcome) -> dict[str, Any]:
    """Run ``job``'s scenario as a TOML table: validated as the run flew it, named after the
    sweep and the run, its vehicle file (if one is given by path) made absolute."""
    scenario = copy_scenarios(sweep.base, 1, [job.seed], [job.overrides])[0]
    table: dict[str, Any] = schema.as_table(scenario, omit_none=True)
    del table["source"]  # set by the loader, not a key of the file
    table["name"] = f"{sweep.name}-run{job.index:06d}"
    sampled = ", ".join(f"{k} = {v!r}" for k, v in job.samples.items()) or "no parameters"
    table["description"] = (
        f"{scenario.description.rstrip()}\n\nRun {job.index} of sweep {sweep.name} "
        f"({sweep.spec.source}): {outcome.status}, {outcome.message}. Sampled: {sampled}; seed {job.seed}."
    )
    model = scenario.vehicle.model
    if model.endswith(".toml") or "/" in model:
        base = Path(sweep.base.source).parent if sweep.base.source else Path.cwd()
        table["vehicle"]["model"] = str((base / model).resolve())
    return table


def write_failure(out: Path, sweep: Sweep, job: Job, outcome: Outcome) -> Path:
    """``failures/run-<index>/scenario.toml`` and its ``summary.json`` (when the run has one)."""
    folder = failure_folder(out, job.index)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        from tailsitter.recording.run_folder import OutputError

        raise OutputError(f"{folder}: not created ({error.strerror or error})") from None
    if outcome.status == "invalid":  # the scenario refuses these values: nothing to replay but them
        text = f"# Run {job.index} of sweep {sweep.name}: {outcome.message}\n" + to_toml(
            {"seed": job.seed, "overrides": dict(job.overrides)}
        )
        with atomic(folder / "overrides.toml") as path:
            path.write_text(text, encoding="utf-8")
        return folder
    with atomic(folder / "scenario.toml") as path:
        path.write_text(to_toml(replay_table(sweep, job, outcome)), encoding="utf-8")
    if outcome.summary is not None:
        with atomic(folder / "summary.json") as path:
            write_summary(path, outcome.summary)
    return folder


def to_toml(table: Mapping[str, Any]) -> str:
    """A table of plain values (what ``tomllib`` reads and :func:`tailsitter.schema.as_table`
    gives) as TOML text that reads back to the same values (floats by their shortest exact
    repr)."""
    lines: list[str] = []
    _emit(table, [], lines)
    return "\n".join(lines).lstrip("\n") + "\n"


def _tables_array(value: Any) -> bool:
    return isinstance(value, list | tuple) and bool(value) and all(isinstance(v, Mapping) for v in value)


def _emit(table: Mapping[str, Any], path: list[str], lines: list[str]) -> None:
    for key, value in table.items():
        if not isinstance(value, Mapping) and not _tables_array(value):
            lines.append(f"{_key(key)} = {_value(value)}")
    for key, value in table.items():
        header = ".".join(_key(k) for k in [*path, key])
        if isinstance(value, Mapping):
            lines += ["", f"[{header}]"]
            _emit(value, [*path, key], lines)
        elif _tables_array(value):
            for item in value:
                lines += ["", f"[[{header}]]"]
                _emit(item, [*path, key], lines)


def _key(key: str) -> str:
    return key if _BARE.match(key) else json.dumps(key, ensure_ascii=False)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # JSON's escapes are TOML basic-string escapes
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"no TOML for {value!r}")
